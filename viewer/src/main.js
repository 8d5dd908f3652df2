// fcgrasp report.html: the grasps of one run in 3D. The payload is the JSON in
// <script type="application/json" id="fcgrasp-data">; see viewer/README in the report.
import {
  AmbientLight, Color, DirectionalLight, PerspectiveCamera, Scene, Vector3, WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import {
  buildContext, buildGraspOverlay, buildNormals, buildObjects, buildPlane, buildPoints, sceneBounds,
} from './scene.js';
import { HandModel } from './hand.js';
import { CONTACT_COLOURS, el, fmt3, halfAngleOf, observedText, prettyJSON, scoreOf } from './util.js';

const PAGE_SIZE = 100;

function readPayload() {
  const node = document.getElementById('fcgrasp-data');
  if (!node) throw new Error('fcgrasp: no #fcgrasp-data element');
  const p = JSON.parse(node.textContent);
  if (!p || typeof p !== 'object') throw new Error('fcgrasp: payload is not an object');
  if (p.format !== 'fcgrasp.report/1') console.warn(`fcgrasp: unexpected payload format ${p.format}`);
  return p;
}

class App {
  constructor(payload) {
    this.payload = payload;
    this.doc = payload.document || {};
    this.grasps = Array.isArray(this.doc.grasps) ? this.doc.grasps : [];
    this.halfAngle = halfAngleOf(this.doc);
    this.bounds = sceneBounds(payload);
    this.scale = this.bounds.radius;
    this.sel = -1;
    this.page = 0;
    this.overlay = null;
    this.handRoot = null;
    this.hand = payload.hand && Array.isArray(payload.hand.links) ? new HandModel(payload.hand) : null;
    this.staticLabels = [];
    this.graspLabels = [];
    this.dirty = true;
    this.ready = false;

    this.view = document.getElementById('view');
    this.labelLayer = document.getElementById('labels');
    this.renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setClearColor(0xffffff, 1);
    this.view.prepend(this.renderer.domElement);
    this.canvas = this.renderer.domElement;

    this.scene = new Scene();
    this.scene.background = new Color(0xffffff);
    this.camera = new PerspectiveCamera(40, 1, this.scale / 200, this.scale * 200);
    this.scene.add(new AmbientLight(0xffffff, 1.2));
    const sun = new DirectionalLight(0xffffff, 1.8);
    this.camera.add(sun);
    sun.position.set(1, 2, 1);
    this.scene.add(this.camera);

    this.buildStatic();
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.enableDamping = false;
    this.controls.addEventListener('change', () => { this.dirty = true; });
    this.resetView();
    this.buildUI();
    new ResizeObserver(() => this.resize()).observe(this.view);
    this.resize();
    window.addEventListener('keydown', (e) => this.onKey(e));
    if (this.grasps.length > 0) this.select(0);
    const loop = () => {
      if (this.dirty) this.renderNow();
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }

  buildStatic() {
    const p = this.payload;
    this.pointSize = 5;
    this.points = buildPoints(p.points, this.pointSize);
    if (this.points) this.scene.add(this.points);
    this.normals = buildNormals(p.points, 0.04 * this.scale);
    if (this.normals) { this.normals.visible = false; this.scene.add(this.normals); }
    this.context = buildContext(p.context, 3);
    if (this.context) this.scene.add(this.context);
    this.up = new Vector3(0, 0, 1);
    const plane = buildPlane(p.support_plane, this.bounds);
    if (plane) { this.scene.add(plane.mesh); this.up.copy(plane.up); }
    const objs = buildObjects(p.objects);
    if (objs) { this.scene.add(objs.group); this.staticLabels.push(...objs.labels); }
  }

  resetView() {
    const c = this.bounds.center;
    const up = this.up.clone().normalize();
    // A three-quarter view from above: any direction not parallel to up, tilted 35° toward it.
    let side = new Vector3(1, 0, 0);
    if (Math.abs(side.dot(up)) > 0.9) side.set(0, 1, 0);
    side.addScaledVector(up, -side.dot(up)).normalize();
    const side2 = new Vector3().crossVectors(up, side);
    const dir = side.multiplyScalar(0.62).addScaledVector(side2, 0.62).addScaledVector(up, 0.48).normalize();
    // With a hand the view takes it in too: the Allegro is about twice a small object's size.
    const room = this.payload.hand ? 2.4 : 1.15;
    const dist = (this.scale / Math.sin(((this.camera.fov / 2) * Math.PI) / 180)) * room;
    this.camera.up.copy(up);
    this.camera.position.copy(c).addScaledVector(dir, dist);
    this.camera.lookAt(c);
    this.controls.target.copy(c);
    this.controls.update();
    this.dirty = true;
  }

  resize() {
    const w = Math.max(1, this.view.clientWidth);
    const h = Math.max(1, this.view.clientHeight);
    this.renderer.setSize(w, h, true);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  // ---------------------------------------------------------------- the side panel
  buildUI() {
    const title = document.getElementById('title');
    title.textContent = this.payload.title || 'fcgrasp';
    document.title = `${this.payload.title || 'fcgrasp'} — fcgrasp report`;
    const sub = document.getElementById('subtitle');
    const nPts = this.payload.points && Array.isArray(this.payload.points.positions) ? this.payload.points.positions.length / 3 : 0;
    sub.textContent = `${this.grasps.length} grasps · ${nPts} points · cone half-angle ${fmt3((this.halfAngle * 180) / Math.PI)}°`
      + (this.doc.units ? ` · units ${this.doc.units}` : '');

    const ctl = document.getElementById('controls');
    const size = el('input', { type: 'range', min: '1', max: '12', step: '1', value: String(this.pointSize), id: 'point-size' });
    size.addEventListener('input', () => {
      this.pointSize = Number(size.value);
      if (this.points) this.points.material.size = this.pointSize;
      if (this.context) this.context.material.size = Math.max(1, this.pointSize / 2);
      this.dirty = true;
    });
    ctl.append(el('label', {}, 'point size ', size));
    if (this.normals) {
      const cb = el('input', { type: 'checkbox', id: 'show-normals' });
      cb.addEventListener('change', () => { this.normals.visible = cb.checked; this.dirty = true; });
      ctl.append(el('label', {}, cb, ' normals'));
    }
    if (this.context) {
      const cb = el('input', { type: 'checkbox', id: 'show-context', checked: '' });
      cb.addEventListener('change', () => { this.context.visible = cb.checked; this.dirty = true; });
      ctl.append(el('label', {}, cb, ' scene'));
    }
    if (this.hand) {
      const cbh = el('input', { type: 'checkbox', id: 'show-hand', checked: '' });
      cbh.addEventListener('change', () => { if (this.handRoot) this.handRoot.visible = cbh.checked; this.dirty = true; });
      ctl.append(el('label', {}, cbh, ' hand'));
      this.showMeshes = this.hand.hasMeshes;
      if (this.hand.hasMeshes) {
        const cbm = el('input', { type: 'checkbox', id: 'hand-meshes', checked: '' });
        cbm.addEventListener('change', () => {
          this.showMeshes = cbm.checked;
          if (this.handRoot) HandModel.setMeshes(this.handRoot, this.showMeshes);
          this.dirty = true;
        });
        ctl.append(el('label', {}, cbm, ' meshes (else boxes)'));
      }
    }
    ctl.append(el('button', { id: 'reset-view', type: 'button', onclick: () => this.resetView() }, 'reset view'));

    this.listEl = document.getElementById('grasp-list');
    this.pagerEl = document.getElementById('pager');
    this.jsonEl = document.getElementById('grasp-json');
    this.infoEl = document.getElementById('grasp-info');
    if (this.grasps.length === 0) {
      const why = this.doc.reason ? `No grasp: ${this.doc.reason}` : 'No grasp in this document.';
      this.listEl.append(el('div', { class: 'empty', text: why }));
    }
    this.renderList();
  }

  pages() { return Math.max(1, Math.ceil(this.grasps.length / PAGE_SIZE)); }

  renderList() {
    const n = this.grasps.length;
    if (n === 0) return;
    this.listEl.replaceChildren();
    const head = el('div', { class: 'row head' },
      el('span', { class: 'rank', text: '#' }), el('span', { class: 'eps', text: 'ε' }),
      el('span', { class: 'score', text: 'score' }), el('span', { class: 'origin', text: 'origin' }),
      el('span', { class: 'obs', text: 'seen' }));
    if (this.hand) head.append(el('span', { class: 'hand', text: 'hand' }));
    this.listEl.append(head);
    const lo = this.page * PAGE_SIZE;
    const hi = Math.min(n, lo + PAGE_SIZE);
    for (let k = lo; k < hi; k++) {
      const g = this.grasps[k];
      const row = el('div', { class: 'row grasp' + (k === this.sel ? ' selected' : ''), 'data-index': String(k), tabindex: '-1' },
        el('span', { class: 'rank', text: String(k + 1) }),
        el('span', { class: 'eps', text: fmt3(g.epsilon) }),
        el('span', { class: 'score', text: fmt3(scoreOf(g)) }),
        el('span', { class: 'origin', text: String(g.origin ?? '') }),
        el('span', { class: 'obs', text: observedText(g) }));
      if (this.hand) {
        const h = g.hand;
        const t = h && typeof h.feasible === 'boolean' ? (h.feasible ? 'hand ✓' : 'hand ✗') : '—';
        const span = el('span', { class: 'hand' + (h && h.feasible ? ' ok' : ' no'), text: t });
        if (h && h.cause) span.title = String(h.cause);
        row.append(span);
      }
      row.addEventListener('click', () => this.select(k));
      this.listEl.append(row);
    }
    this.pagerEl.replaceChildren();
    if (n > PAGE_SIZE) {
      const prev = el('button', { type: 'button', id: 'page-prev', onclick: () => this.setPage(this.page - 1) }, '◀ prev');
      const next = el('button', { type: 'button', id: 'page-next', onclick: () => this.setPage(this.page + 1) }, 'next ▶');
      if (this.page === 0) prev.disabled = true;
      if (this.page >= this.pages() - 1) next.disabled = true;
      this.pagerEl.append(prev, el('span', { id: 'page-info', text: ` page ${this.page + 1}/${this.pages()} ` }), next);
    }
  }

  setPage(p) {
    const q = Math.min(Math.max(0, p), this.pages() - 1);
    if (q === this.page) return;
    this.page = q;
    this.renderList();
  }

  onKey(e) {
    if (e.target && (e.target.tagName === 'INPUT' || e.target.tagName === 'TEXTAREA')) return;
    if (this.grasps.length === 0) return;
    let d = 0;
    if (e.key === 'n' || e.key === 'ArrowDown' || e.key === 'ArrowRight') d = 1;
    else if (e.key === 'p' || e.key === 'ArrowUp' || e.key === 'ArrowLeft') d = -1;
    if (!d) return;
    e.preventDefault();
    this.select(Math.min(Math.max(0, (this.sel < 0 ? 0 : this.sel + d)), this.grasps.length - 1));
  }

  // ---------------------------------------------------------------- selection
  select(k) {
    k = Number(k);
    if (!Number.isInteger(k) || k < 0 || k >= this.grasps.length) return false;
    this.sel = k;
    const g = this.grasps[k];
    if (this.overlay) { this.scene.remove(this.overlay.group); disposeTree(this.overlay.group); }
    this.overlay = buildGraspOverlay(g, this.halfAngle, this.scale);
    this.scene.add(this.overlay.group);
    this.graspLabels = this.overlay.labels;
    if (this.handRoot) { this.scene.remove(this.handRoot); this.handRoot = null; }
    let handNote = '';
    if (this.hand) {
      this.handRoot = this.hand.build(k, this.showMeshes);
      if (this.handRoot) {
        const cb = document.getElementById('show-hand');
        this.handRoot.visible = !cb || cb.checked;
        this.scene.add(this.handRoot);
      } else handNote = ' · no hand pose';
      const h = g.hand;
      if (h && typeof h.feasible === 'boolean') handNote = ` · hand ${h.feasible ? '✓' : '✗'}${h.cause && !h.feasible ? ' ' + h.cause : ''}` + handNote;
    }
    const wantPage = Math.floor(k / PAGE_SIZE);
    if (wantPage !== this.page) { this.page = wantPage; this.renderList(); } else {
      for (const r of this.listEl.querySelectorAll('.row.selected')) r.classList.remove('selected');
    }
    const row = this.listEl.querySelector(`.row[data-index="${k}"]`);
    if (row) { row.classList.add('selected'); row.scrollIntoView({ block: 'nearest' }); }
    this.infoEl.replaceChildren(
      el('b', { text: `grasp ${k + 1} of ${this.grasps.length}` }),
      ` · ε ${fmt3(g.epsilon)} · score ${fmt3(scoreOf(g))} · ${g.origin ?? ''} · seen ${observedText(g)}${handNote}`,
    );
    this.jsonEl.textContent = prettyJSON(g);
    this.rebuildLabels();
    this.dirty = true;
    return true;
  }

  rebuildLabels() {
    this.labelLayer.replaceChildren();
    this.labelNodes = [...this.staticLabels, ...this.graspLabels].map((l) => {
      const d = el('div', { class: l.cls, text: l.text });
      if (l.colour) d.style.color = l.colour;
      this.labelLayer.append(d);
      return { node: d, at: l.at };
    });
  }

  // ---------------------------------------------------------------- rendering, projection
  renderNow() {
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
    this.placeLabels();
    this.dirty = false;
    if (!this.ready) { this.ready = true; window.fcgrasp.ready = true; }
  }

  // Canvas-local CSS pixels of a world point, and whether it is in front of the camera.
  toCanvas(p) {
    const v = new Vector3().fromArray(p).project(this.camera);
    const w = this.canvas.clientWidth;
    const h = this.canvas.clientHeight;
    return [((v.x + 1) / 2) * w, ((1 - v.y) / 2) * h, v.z >= -1 && v.z <= 1];
  }

  placeLabels() {
    if (!this.labelNodes) this.rebuildLabels();
    for (const { node, at } of this.labelNodes) {
      const [x, y, vis] = this.toCanvas(at.toArray());
      node.style.display = vis ? '' : 'none';
      node.style.transform = `translate(${Math.round(x)}px, ${Math.round(y)}px)`;
    }
  }

  project(p) {
    this.camera.updateMatrixWorld();
    const [x, y] = this.toCanvas(p);
    const r = this.canvas.getBoundingClientRect();
    return [r.left + window.scrollX + x, r.top + window.scrollY + y];
  }

  tipCentres(k) {
    if (!this.hand) return null;
    k = Number(k);
    if (k !== this.sel && !this.select(k)) return null;
    return this.handRoot ? this.hand.tipCentres(this.handRoot, this.grasps[k]) : null;
  }
}

function disposeTree(o) {
  o.traverse((c) => {
    if (c.geometry) c.geometry.dispose();
    if (c.material) c.material.dispose();
  });
}

function showError(e) {
  const box = document.getElementById('error');
  if (box) { box.textContent = String(e && e.message ? e.message : e); box.hidden = false; }
}

const api = {
  ready: false,
  contactColours: CONTACT_COLOURS.slice(),
  select: (k) => app && app.select(k),
  selected: () => (app ? app.sel : -1),
  count: () => (app ? app.grasps.length : 0),
  project: (p) => app.project(p),
  tipCentres: (k) => (app ? app.tipCentres(k) : null),
  renderNow: () => app && app.renderNow(),
  resetView: () => app && app.resetView(),
};
window.fcgrasp = api;
let app = null;
try {
  app = new App(readPayload());
  api.app = app;
} catch (e) {
  showError(e);
  throw e;
}
