// The static scene (searched points, normals, context cloud, support plane, object boxes) and the
// per-grasp overlay (contacts, friction cones, forces, concurrency point).
import {
  ArrowHelper, BoxGeometry, CanvasTexture, BufferGeometry, Color, ConeGeometry, DoubleSide, EdgesGeometry,
  Float32BufferAttribute, Group, LineBasicMaterial, LineSegments, Mesh, MeshBasicMaterial,
  PlaneGeometry, Points, PointsMaterial, Quaternion, SphereGeometry, Sphere, Vector3, Box3,
} from 'three';
import { CONTACT_COLOURS, CONTEXT_COLOUR, INFERRED_COLOUR, OBSERVED_COLOUR } from './util.js';

// A round point sprite (points are discs, not squares).
let disc = null;
function discTexture() {
  if (disc) return disc;
  const c = document.createElement('canvas');
  c.width = c.height = 64;
  const g = c.getContext('2d');
  g.fillStyle = '#fff';
  g.beginPath();
  g.arc(32, 32, 30, 0, 2 * Math.PI);
  g.fill();
  disc = new CanvasTexture(c);
  return disc;
}

function finiteTriples(arr) {
  return Array.isArray(arr) && arr.length % 3 === 0 && arr.length > 0;
}

// The bounding sphere of the searched points (and the grasps' contacts when there are no points).
export function sceneBounds(payload) {
  const box = new Box3();
  const pos = payload.points && payload.points.positions;
  const v = new Vector3();
  if (finiteTriples(pos)) {
    for (let i = 0; i < pos.length; i += 3) box.expandByPoint(v.set(pos[i], pos[i + 1], pos[i + 2]));
  }
  const grasps = (payload.document && payload.document.grasps) || [];
  if (box.isEmpty()) {
    for (const g of grasps) for (const p of g.positions || []) box.expandByPoint(v.fromArray(p));
  }
  if (box.isEmpty()) box.expandByPoint(v.set(0, 0, 0));
  const s = box.getBoundingSphere(new Sphere());
  if (!(s.radius > 0)) s.radius = 0.05;
  return s;
}

export function buildPoints(points, size) {
  if (!points || !finiteTriples(points.positions)) return null;
  const pos = points.positions;
  const n = pos.length / 3;
  const geo = new BufferGeometry();
  geo.setAttribute('position', new Float32BufferAttribute(pos, 3));
  const col = new Float32Array(n * 3);
  const obs = new Color(OBSERVED_COLOUR);
  const inf = new Color(INFERRED_COLOUR);
  const o = points.observed;
  for (let i = 0; i < n; i++) {
    const c = Array.isArray(o) && o.length === n && !o[i] ? inf : obs;
    col[3 * i] = c.r; col[3 * i + 1] = c.g; col[3 * i + 2] = c.b;
  }
  geo.setAttribute('color', new Float32BufferAttribute(col, 3));
  const mat = new PointsMaterial({ size, sizeAttenuation: false, vertexColors: true, map: discTexture(), alphaTest: 0.5 });
  const obj = new Points(geo, mat);
  obj.name = 'points';
  return obj;
}

export function buildNormals(points, length) {
  if (!points || !finiteTriples(points.positions) || !Array.isArray(points.normals)) return null;
  const p = points.positions;
  const nn = points.normals;
  if (nn.length !== p.length) return null;
  const seg = new Float32Array(p.length * 2);
  for (let i = 0; i < p.length; i += 3) {
    seg[2 * i] = p[i]; seg[2 * i + 1] = p[i + 1]; seg[2 * i + 2] = p[i + 2];
    seg[2 * i + 3] = p[i] + length * nn[i];
    seg[2 * i + 4] = p[i + 1] + length * nn[i + 1];
    seg[2 * i + 5] = p[i + 2] + length * nn[i + 2];
  }
  const geo = new BufferGeometry();
  geo.setAttribute('position', new Float32BufferAttribute(seg, 3));
  const obj = new LineSegments(geo, new LineBasicMaterial({ color: 0x6f8faf }));
  obj.name = 'normals';
  return obj;
}

export function buildContext(context, size) {
  if (!context || !finiteTriples(context.positions)) return null;
  const geo = new BufferGeometry();
  geo.setAttribute('position', new Float32BufferAttribute(context.positions, 3));
  const obj = new Points(geo, new PointsMaterial({ size, sizeAttenuation: false, color: CONTEXT_COLOUR, map: discTexture(), alphaTest: 0.5 }));
  obj.name = 'context';
  return obj;
}

// The plane a·x+b·y+c·z+d=0 as a translucent square centred under the scene's centre.
// Returns {mesh, up} where up is the plane's unit normal on the objects' side.
export function buildPlane(plane, bounds) {
  if (!Array.isArray(plane) || plane.length !== 4 || !plane.every(Number.isFinite)) return null;
  const n = new Vector3(plane[0], plane[1], plane[2]);
  const len = n.length();
  if (!(len > 0)) return null;
  n.divideScalar(len);
  const d = plane[3] / len;
  const dist = n.dot(bounds.center) + d; // signed distance of the scene's centre
  const up = dist >= 0 ? n.clone() : n.clone().negate();
  const foot = bounds.center.clone().addScaledVector(n, -dist);
  const side = Math.max(3 * bounds.radius, 4 * Math.abs(dist));
  const mesh = new Mesh(
    new PlaneGeometry(side, side),
    new MeshBasicMaterial({ color: 0x9fb7c9, transparent: true, opacity: 0.25, side: DoubleSide, depthWrite: false }),
  );
  mesh.quaternion.setFromUnitVectors(new Vector3(0, 0, 1), up);
  mesh.position.copy(foot);
  mesh.name = 'support_plane';
  const edge = new LineSegments(new EdgesGeometry(mesh.geometry), new LineBasicMaterial({ color: 0x7a95aa }));
  mesh.add(edge);
  return { mesh, up };
}

export function buildObjects(objects) {
  if (!Array.isArray(objects) || objects.length === 0) return null;
  const group = new Group();
  group.name = 'objects';
  const labels = [];
  for (const o of objects) {
    if (!Array.isArray(o.bbox_min) || !Array.isArray(o.bbox_max)) continue;
    const lo = new Vector3().fromArray(o.bbox_min);
    const hi = new Vector3().fromArray(o.bbox_max);
    const size = hi.clone().sub(lo);
    const geo = new EdgesGeometry(new BoxGeometry(Math.max(size.x, 1e-6), Math.max(size.y, 1e-6), Math.max(size.z, 1e-6)));
    const box = new LineSegments(geo, new LineBasicMaterial({ color: 0xe08a1e }));
    box.position.copy(lo.clone().add(hi).multiplyScalar(0.5));
    group.add(box);
    labels.push({ text: `object ${o.id}`, at: hi.clone(), cls: 'objlabel' });
  }
  return { group, labels };
}

// One grasp's overlay. `scale` is the scene's bounding radius.
export function buildGraspOverlay(g, halfAngle, scale) {
  const group = new Group();
  group.name = 'grasp';
  const labels = [];
  const contacts = [];
  const r = 0.015 * scale;
  const coneH = 0.12 * scale;
  const sphereGeo = new SphereGeometry(r, 20, 14);
  const coneGeo = new ConeGeometry(coneH * Math.tan(halfAngle), coneH, 32, 1, true);
  coneGeo.translate(0, -coneH / 2, 0); // apex at the origin, opening along -y
  const P = g.positions || [];
  const N = g.normals || [];
  const F = g.forces || [];
  let fmax = 0;
  for (const f of F) fmax = Math.max(fmax, Math.hypot(f[0], f[1], f[2]));
  for (let i = 0; i < 4 && i < P.length; i++) {
    const colour = CONTACT_COLOURS[i];
    const p = new Vector3().fromArray(P[i]);
    // The contact: unlit, on top of everything (transparent queue, drawn last).
    const s = new Mesh(sphereGeo, new MeshBasicMaterial({ color: colour, depthTest: false, depthWrite: false, transparent: true, opacity: 1 }));
    s.position.copy(p);
    s.renderOrder = 1000;
    s.name = `contact${i + 1}`;
    group.add(s);
    contacts.push(s);
    labels.push({ text: String(i + 1), at: p.clone(), cls: 'clabel', colour });
    if (N[i]) {
      const n = new Vector3().fromArray(N[i]).normalize();
      const cone = new Mesh(coneGeo, new MeshBasicMaterial({ color: colour, transparent: true, opacity: 0.22, side: DoubleSide, depthWrite: false }));
      cone.quaternion.copy(new Quaternion().setFromUnitVectors(new Vector3(0, -1, 0), n));
      cone.position.copy(p);
      cone.renderOrder = 10;
      group.add(cone);
    }
    if (F[i] && fmax > 0) {
      const f = new Vector3().fromArray(F[i]);
      const len = (f.length() / fmax) * 0.25 * scale;
      if (len > 1e-9) {
        const arrow = new ArrowHelper(f.clone().normalize(), p, len, new Color(colour).multiplyScalar(0.75).getHex(), 0.25 * len, 0.12 * len);
        arrow.name = `force${i + 1}`;
        group.add(arrow);
      }
    }
  }
  if (Array.isArray(g.concurrency_point) && g.concurrency_point.length === 3) {
    const c = new Vector3().fromArray(g.concurrency_point);
    const core = new Mesh(new SphereGeometry(0.6 * r, 12, 8), new MeshBasicMaterial({ color: 0x000000, depthTest: false, transparent: true }));
    const shell = new Mesh(new SphereGeometry(r, 12, 8), new MeshBasicMaterial({ color: 0xffffff, wireframe: true, depthTest: false, transparent: true }));
    core.position.copy(c); shell.position.copy(c);
    core.renderOrder = 900; shell.renderOrder = 899;
    core.name = 'concurrency_point';
    group.add(shell, core);
  }
  return { group, labels, contacts };
}
