// Small helpers shared by the page's modules.
import { Matrix4 } from 'three';

// The contact colours of report.png (contact 1..4).
// report.png's finger colours (report/colours.cpp, finger_colour_rgb) and its lavender for
// inferred points (inferred_bgr), so that a contact is the same colour in both.
export const CONTACT_COLOURS = ['#dc1e28', '#1e5adc', '#14a03c', '#f58c00'];
export const OBSERVED_COLOUR = '#8c8c8c';
export const INFERRED_COLOUR = '#aa82c8';
export const CONTEXT_COLOUR = '#d5dbe0';

// A column-major 4x4 (16 numbers) as a Matrix4; identity when absent or malformed.
export function matrixFrom(a) {
  const m = new Matrix4();
  if (Array.isArray(a) && a.length === 16 && a.every(Number.isFinite)) m.fromArray(a);
  return m;
}

export function fmt3(x) {
  if (typeof x !== 'number' || !Number.isFinite(x)) return '—';
  return x.toPrecision(3);
}

// The grasp's score, falling back to epsilon (grasps.json writes score only when it differs).
export function scoreOf(g) {
  return typeof g.score === 'number' ? g.score : g.epsilon;
}

// "3/4" from observed (4 bools) or num_inferred; "—" when neither is known.
export function observedText(g) {
  if (Array.isArray(g.observed)) return `${g.observed.filter(Boolean).length}/${g.observed.length}`;
  if (typeof g.num_inferred === 'number') return `${4 - g.num_inferred}/4`;
  return '—';
}

// Friction cone half-angle (radians) from the document's parameters (default 10°).
export function halfAngleOf(doc) {
  const p = (doc && doc.parameters) || {};
  const deg = p.half_angle_deg ?? p.friction_half_angle_deg ?? p.cone_half_angle_deg;
  if (typeof deg === 'number' && deg > 0 && deg < 90) return (deg * Math.PI) / 180;
  const mu = p.mu ?? p.friction_coefficient ?? p.friction;
  if (typeof mu === 'number' && mu > 0) return Math.atan(mu);
  return (10 * Math.PI) / 180;
}

// JSON with arrays of numbers on one line (a grasps.json entry reads better that way).
export function prettyJSON(v, indent = '') {
  const next = indent + '  ';
  if (Array.isArray(v)) {
    if (v.length === 0) return '[]';
    if (v.every((x) => x === null || typeof x !== 'object')) return '[' + v.map((x) => JSON.stringify(x)).join(', ') + ']';
    return '[\n' + v.map((x) => next + prettyJSON(x, next)).join(',\n') + '\n' + indent + ']';
  }
  if (v && typeof v === 'object') {
    const keys = Object.keys(v);
    if (keys.length === 0) return '{}';
    return '{\n' + keys.map((k) => next + JSON.stringify(k) + ': ' + prettyJSON(v[k], next)).join(',\n') + '\n' + indent + '}';
  }
  return JSON.stringify(v);
}

export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

// Base64 to ArrayBuffer (the hand's STL meshes).
export function base64ToBuffer(s) {
  const bin = atob(s);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out.buffer;
}
