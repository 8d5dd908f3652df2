// Development helper: build a report payload (fcgrasp.report/1) from an fcgrasp output folder, as
// fcgrasp does natively.  node dev_payload.mjs FOLDER OUT.json [--fake-hand] [--fake-scene] [--title T]
//   --fake-hand   a made-up hand: a palm link (an STL tetrahedron and a box) and one tip link per
//                 contact (a box and a sphere of tip_radius) at p - r*n; no pose for every 5th grasp
//                 (but the first two and the last), and hand.feasible in the document's grasps
//   --fake-scene  a support plane under the points, one object box, a context cloud on the plane
import { readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';

const args = process.argv.slice(2);
const flag = (f) => { const i = args.indexOf(f); if (i >= 0) { args.splice(i, 1); return true; } return false; };
const opt = (f) => { const i = args.indexOf(f); if (i >= 0) { const v = args[i + 1]; args.splice(i, 2); return v; } return undefined; };
const fakeHand = flag('--fake-hand');
const fakeScene = flag('--fake-scene');
const title = opt('--title');
const [folder, out] = args;
if (!out) { console.error('usage: node dev_payload.mjs FOLDER OUT.json [--fake-hand] [--fake-scene] [--title T]'); process.exit(2); }

export function readPCD(buf) {
  let end = 0;
  const header = {};
  for (;;) {
    const nl = buf.indexOf(10, end);
    if (nl < 0) throw new Error('PCD: truncated header');
    const line = buf.subarray(end, nl).toString('latin1').trim();
    end = nl + 1;
    if (line === '' || line.startsWith('#')) continue;
    const [key, ...rest] = line.split(/\s+/);
    header[key.toUpperCase()] = rest;
    if (key.toUpperCase() === 'DATA') break;
  }
  const fields = header.FIELDS;
  const size = header.SIZE.map(Number);
  const type = header.TYPE;
  const count = (header.COUNT || fields.map(() => '1')).map(Number);
  const n = Number(header.POINTS ? header.POINTS[0] : Number(header.WIDTH[0]) * Number(header.HEIGHT[0]));
  const mode = header.DATA[0];
  const cols = {};
  fields.forEach((f) => { cols[f] = new Float64Array(n); });
  if (mode === 'ascii') {
    const lines = buf.subarray(end).toString('latin1').split('\n').filter((l) => l.trim() !== '');
    for (let i = 0; i < n; i++) {
      const v = lines[i].trim().split(/\s+/).map(Number);
      let c = 0;
      fields.forEach((f, j) => { cols[f][i] = v[c]; c += count[j]; });
    }
  } else if (mode === 'binary') {
    const stride = size.reduce((a, s, j) => a + s * count[j], 0);
    const dv = new DataView(buf.buffer, buf.byteOffset + end, n * stride);
    for (let i = 0; i < n; i++) {
      let o = i * stride;
      fields.forEach((f, j) => {
        const s = size[j], t = type[j];
        let v;
        if (t === 'F') v = s === 4 ? dv.getFloat32(o, true) : dv.getFloat64(o, true);
        else if (t === 'U') v = s === 1 ? dv.getUint8(o) : s === 2 ? dv.getUint16(o, true) : dv.getUint32(o, true);
        else v = s === 1 ? dv.getInt8(o) : s === 2 ? dv.getInt16(o, true) : dv.getInt32(o, true);
        cols[f][i] = v;
        o += s * count[j];
      });
    }
  } else throw new Error(`PCD: DATA ${mode} not supported here`);
  return { n, cols };
}

const doc = JSON.parse(readFileSync(path.join(folder, 'grasps.json'), 'utf8'));
const pcd = readPCD(readFileSync(path.join(folder, 'points.pcd')));
const positions = [], normals = [], observed = [];
const r6 = (x) => Math.round(x * 1e6) / 1e6;
for (let i = 0; i < pcd.n; i++) {
  const { x, y, z } = pcd.cols;
  if (![x[i], y[i], z[i]].every(Number.isFinite)) continue;
  positions.push(r6(x[i]), r6(y[i]), r6(z[i]));
  const nx = pcd.cols.normal_x, ny = pcd.cols.normal_y, nz = pcd.cols.normal_z;
  if (nx) normals.push(r6(nx[i]), r6(ny[i]), r6(nz[i]));
  observed.push(pcd.cols.observed ? (pcd.cols.observed[i] ? 1 : 0) : 1);
}
const payload = {
  format: 'fcgrasp.report/1',
  title: title || path.basename(folder),
  document: doc,
  points: { positions, normals: normals.length === positions.length ? normals : [], observed },
  context: null,
  support_plane: null,
  objects: null,
  hand: null,
};

const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
for (let i = 0; i < positions.length; i += 3) for (let a = 0; a < 3; a++) { lo[a] = Math.min(lo[a], positions[i + a]); hi[a] = Math.max(hi[a], positions[i + a]); }
const centre = lo.map((v, a) => (v + hi[a]) / 2);

// Objects from the PCD's object field (a label per point, 0 = none), as the runner writes them.
if (pcd.cols.object) {
  const boxes = new Map();
  for (let i = 0; i < pcd.n; i++) {
    const id = pcd.cols.object[i];
    if (!id) continue;
    const b = boxes.get(id) || { id, lo: [Infinity, Infinity, Infinity], hi: [-Infinity, -Infinity, -Infinity], s: [0, 0, 0], n: 0 };
    const v = [pcd.cols.x[i], pcd.cols.y[i], pcd.cols.z[i]];
    v.forEach((c, a) => { b.lo[a] = Math.min(b.lo[a], c); b.hi[a] = Math.max(b.hi[a], c); b.s[a] += c; });
    b.n++;
    boxes.set(id, b);
  }
  if (boxes.size) payload.objects = [...boxes.values()].map((b) => ({ id: b.id, centroid: b.s.map((c) => c / b.n), bbox_min: b.lo, bbox_max: b.hi }));
}

if (fakeScene) {
  const z0 = lo[2] - 0.002;
  payload.support_plane = [0, 0, 1, -z0];
  payload.objects = [{ id: 1, centroid: centre, bbox_min: lo, bbox_max: hi }];
  const ctx = [];
  const ext = Math.max(hi[0] - lo[0], hi[1] - lo[1]) * 1.5;
  for (let i = 0; i < 4000; i++) ctx.push(r6(centre[0] + (Math.random() - 0.5) * 2 * ext), r6(centre[1] + (Math.random() - 0.5) * 2 * ext), r6(z0));
  payload.context = { positions: ctx };
}

// A binary STL tetrahedron (for the palm's visual mesh).
function tetraSTL(s) {
  const v = [[0, 0, 0], [s, 0, 0], [0, s, 0], [0, 0, s]];
  const f = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
  const b = Buffer.alloc(84 + 50 * f.length);
  b.writeUInt32LE(f.length, 80);
  f.forEach((t, i) => {
    let o = 84 + 50 * i + 12;
    for (const vi of t) for (const c of v[vi]) { b.writeFloatLE(c, o); o += 4; }
  });
  return b.toString('base64');
}
const colMajor = (t) => [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, t[0], t[1], t[2], 1];
const I = colMajor([0, 0, 0]);

if (fakeHand) {
  const r = 0.008;
  const links = [{ name: 'palm_link', mesh_stl_base64: tetraSTL(0.03), visual_origin: colMajor([-0.01, -0.01, -0.01]),
    boxes: [{ size: [0.04, 0.04, 0.01], origin: I }], spheres: [] }];
  for (const name of ['index_tip', 'middle_tip', 'ring_tip', 'thumb_tip']) {
    links.push({ name, mesh_stl_base64: null, visual_origin: I, boxes: [{ size: [2 * r, 2 * r, 2 * r], origin: I }], spheres: [{ radius: r, origin: I }] });
  }
  const last = doc.grasps.length - 1;
  const poses = doc.grasps.map((g, k) => {
    if (k % 5 === 4 && k !== last) return null;
    const tips = g.positions.map((p, i) => p.map((c, a) => c - r * g.normals[i][a]));
    const palm = [0, 1, 2].map((a) => tips.reduce((s, t) => s + t[a], 0) / 4 + (a === 2 ? 0.06 : 0));
    // Tip link j (links[1 + j]) takes contact (j + 1) % 4: the page must follow hand.fingers.
    return [colMajor(palm), ...[0, 1, 2, 3].map((j) => colMajor(tips[(j + 1) % 4]))];
  });
  doc.grasps.forEach((g, k) => {
    const tipName = (i) => links[1 + ((i + 3) % 4)].name; // the link taking contact i
    g.hand = { feasible: poses[k] !== null, cause: poses[k] ? 'feasible' : 'reach', fingers: [0, 1, 2, 3].map(tipName), palm_pose: poses[k] ? poses[k][0] : null,
      joints: [], pregrasp_joints: [], tip_error: poses[k] ? 0 : null, clearance: poses[k] ? 0.004 : null };
  });
  payload.hand = { name: 'fake_hand', tip_radius: r, links, tip_links: [1, 2, 3, 4], poses };
}
writeFileSync(out, JSON.stringify(payload));
console.log(`dev_payload.mjs: ${out}: ${positions.length / 3} points, ${doc.grasps.length} grasps${fakeHand ? ', fake hand' : ''}${fakeScene ? ', fake scene' : ''}`);
