// The report.html viewer in a real headless browser.
//   node test_viewer.mjs --html PAGE.html --out SCREENSHOT_DIR [--expect-hand]
// Browser: $FCGRASP_CHROMIUM, else chromium-headless-shell, chromium or chromium-browser on PATH or
// in the usual places; none: "SKIP: no browser", exit 77 (exit 1 when CI=true).
// puppeteer-core comes from $FCGRASP_NODE_MODULES (the build tree's viewer/node_modules), else
// from a node_modules beside or above this script or the current directory.
// Exit 0: all passed; 1: a check failed (one line "FAIL: reason"); 77: skipped.
import { accessSync, constants, existsSync, mkdirSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import zlib from 'node:zlib';

const here = path.dirname(fileURLToPath(import.meta.url));
const ci = /^(1|true|yes)$/i.test(process.env.CI || '');
function fail(msg) { console.log(`FAIL: ${msg}`); process.exit(1); }
function skip(msg) {
  if (ci) { console.log(`FAIL: ${msg} (CI=true: not skipping)`); process.exit(1); }
  console.log(`SKIP: ${msg}`); process.exit(77);
}

// ------------------------------------------------------------------ arguments
const argv = process.argv.slice(2);
let html = null, out = null, expectHand = false;
for (let i = 0; i < argv.length; i++) {
  if (argv[i] === '--html') html = argv[++i];
  else if (argv[i] === '--out') out = argv[++i];
  else if (argv[i] === '--expect-hand') expectHand = true;
  else { console.log(`usage: node test_viewer.mjs --html PAGE.html --out DIR [--expect-hand] (unknown ${argv[i]})`); process.exit(2); }
}
if (!html || !out) { console.log('usage: node test_viewer.mjs --html PAGE.html --out DIR [--expect-hand]'); process.exit(2); }
if (!existsSync(html)) fail(`no page ${html}`);
mkdirSync(out, { recursive: true });

// ------------------------------------------------------------------ browser and puppeteer-core
function isExec(p) { try { accessSync(p, constants.X_OK); return true; } catch { return false; } }
function findBrowser() {
  if (process.env.FCGRASP_CHROMIUM) return isExec(process.env.FCGRASP_CHROMIUM) ? process.env.FCGRASP_CHROMIUM : null;
  const names = ['chromium-headless-shell', 'chromium', 'chromium-browser'];
  const dirs = (process.env.PATH || '').split(path.delimiter).filter(Boolean)
    .concat(['/usr/bin', '/usr/local/bin', '/usr/lib/chromium', '/usr/lib/chromium-browser', '/snap/bin']);
  for (const n of names) for (const d of dirs) { const p = path.join(d, n); if (isExec(p)) return p; }
  return null;
}
function loadPuppeteer() {
  const roots = [process.env.FCGRASP_NODE_MODULES, path.join(here, 'node_modules'), path.join(here, '..', '..', 'viewer', 'node_modules'),
    path.join(process.cwd(), 'node_modules')].filter(Boolean);
  for (const r of roots) {
    if (!existsSync(path.join(r, 'puppeteer-core'))) continue;
    return createRequire(path.join(path.resolve(r), 'noop.js'))('puppeteer-core');
  }
  try { return createRequire(import.meta.url)('puppeteer-core'); } catch { return null; }
}
const browserPath = findBrowser();
if (!browserPath) skip('no browser');
const puppeteer = loadPuppeteer();
if (!puppeteer) skip('no puppeteer-core (set FCGRASP_NODE_MODULES to the build tree\'s viewer/node_modules)');

// ------------------------------------------------------------------ PNG decoding (8-bit RGB/RGBA)
function decodePNG(buf) {
  let o = 8, w = 0, h = 0, ct = 0, depth = 0, interlace = 0;
  const idat = [];
  while (o < buf.length) {
    const len = buf.readUInt32BE(o); const type = buf.toString('latin1', o + 4, o + 8);
    const data = buf.subarray(o + 8, o + 8 + len);
    if (type === 'IHDR') { w = data.readUInt32BE(0); h = data.readUInt32BE(4); depth = data[8]; ct = data[9]; interlace = data[12]; }
    else if (type === 'IDAT') idat.push(data);
    else if (type === 'IEND') break;
    o += 12 + len;
  }
  if (depth !== 8 || (ct !== 2 && ct !== 6) || interlace) throw new Error(`PNG: unsupported (depth ${depth}, colour type ${ct})`);
  const bpp = ct === 6 ? 4 : 3;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = w * bpp;
  const px = Buffer.alloc(w * h * 4);
  let prev = Buffer.alloc(stride);
  for (let y = 0; y < h; y++) {
    const f = raw[y * (stride + 1)];
    const line = Buffer.from(raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1)));
    for (let x = 0; x < stride; x++) {
      const a = x >= bpp ? line[x - bpp] : 0, b = prev[x], c = x >= bpp ? prev[x - bpp] : 0;
      let v = line[x];
      if (f === 1) v += a; else if (f === 2) v += b; else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) { const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c); v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      line[x] = v & 255;
    }
    for (let x = 0; x < w; x++) {
      px[(y * w + x) * 4] = line[x * bpp]; px[(y * w + x) * 4 + 1] = line[x * bpp + 1]; px[(y * w + x) * 4 + 2] = line[x * bpp + 2];
      px[(y * w + x) * 4 + 3] = bpp === 4 ? line[x * bpp + 3] : 255;
    }
    prev = line;
  }
  return { w, h, px };
}
const hex = (s) => [1, 3, 5].map((i) => parseInt(s.slice(i, i + 2), 16));
function pixel(img, x, y) { const i = (y * img.w + x) * 4; return [img.px[i], img.px[i + 1], img.px[i + 2]]; }
function near(a, b, tol) { return Math.abs(a[0] - b[0]) <= tol && Math.abs(a[1] - b[1]) <= tol && Math.abs(a[2] - b[2]) <= tol; }
// Whether colour c appears within `rad` pixels of (x, y).
function colourNear(img, x, y, c, rad = 3, tol = 3) {
  const cx = Math.round(x), cy = Math.round(y);
  for (let dy = -rad; dy <= rad; dy++) for (let dx = -rad; dx <= rad; dx++) {
    const px = cx + dx, py = cy + dy;
    if (px < 0 || py < 0 || px >= img.w || py >= img.h) continue;
    if (near(pixel(img, px, py), c, tol)) return true;
  }
  return false;
}

// ------------------------------------------------------------------ the run
// report.png's finger colours (report/colours.cpp, finger_colour_rgb).
const CONTACT_HEX = ['#dc1e28', '#1e5adc', '#14a03c', '#f58c00'];
const CONTACT = CONTACT_HEX.map(hex);
const W = 1280, H = 800;
let browser;
const problems = [];
async function main() {
  browser = await puppeteer.launch({
    executablePath: browserPath,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--use-gl=angle',
      '--ignore-gpu-blocklist', '--disable-dev-shm-usage', '--allow-file-access-from-files', '--no-first-run', `--window-size=${W},${H}`],
    defaultViewport: { width: W, height: H, deviceScaleFactor: 1 },
    protocolTimeout: 120000,
  });
  const page = await browser.newPage();
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message || e}`));
  page.on('request', (r) => { const u = r.url(); if (!u.startsWith('file:') && !u.startsWith('data:') && !u.startsWith('blob:')) problems.push(`network request: ${u}`); });
  page.on('requestfailed', (r) => problems.push(`request failed: ${r.url()}`));
  await page.goto(pathToFileURL(path.resolve(html)).href, { waitUntil: 'load', timeout: 60000 });
  try {
    await page.waitForFunction(() => window.fcgrasp && window.fcgrasp.ready === true, { timeout: 60000, polling: 100 });
  } catch { fail(`window.fcgrasp.ready never became true${problems.length ? ': ' + problems[0] : ''}`); }
  const frame = () => page.evaluate(() => new Promise((res) => { window.fcgrasp.renderNow(); requestAnimationFrame(() => requestAnimationFrame(() => res())); }));
  await frame();
  // 1. no console error, no page error, nothing from the network
  if (problems.length) fail(problems[0]);
  const gl = await page.evaluate(() => {
    const c = document.querySelector('#view canvas');
    const g = c && (c.getContext('webgl2') || c.getContext('webgl'));
    return g ? String(g.getParameter(g.VERSION)) : null;
  });
  if (!gl) fail('no WebGL context on the canvas');
  console.log(`ok 1 - page loaded without errors (${gl})`);

  const payload = await page.evaluate(() => JSON.parse(document.getElementById('fcgrasp-data').textContent));
  const grasps = (payload.document && payload.document.grasps) || [];
  const count = await page.evaluate(() => window.fcgrasp.count());
  if (count !== grasps.length) fail(`fcgrasp.count() = ${count}, the payload has ${grasps.length} grasps`);
  const rect = await page.evaluate(() => { const r = document.querySelector('#view canvas').getBoundingClientRect(); return { x: r.left, y: r.top, w: r.width, h: r.height }; });
  if (rect.w < 100 || rect.h < 100) fail(`canvas is ${rect.w}x${rect.h} CSS pixels`);

  // 2. the canvas is not blank
  const shot = async (name) => { const b = Buffer.from(await page.screenshot({ type: 'png' })); writeFileSync(path.join(out, name), b); return decodePNG(b); };
  let img = await shot('initial.png');
  const bg = [255, 255, 255];
  let nonBg = 0; const colours = new Set();
  for (let y = Math.ceil(rect.y); y < Math.floor(rect.y + rect.h); y += 1) for (let x = Math.ceil(rect.x); x < Math.floor(rect.x + rect.w); x += 1) {
    const p = pixel(img, x, y);
    if (!near(p, bg, 8)) { nonBg++; colours.add((p[0] << 16) | (p[1] << 8) | p[2]); }
  }
  const area = rect.w * rect.h;
  if (nonBg < 0.01 * area || colours.size < 20) fail(`canvas looks blank: ${nonBg} non-background pixels of ${Math.round(area)}, ${colours.size} colours`);
  console.log(`ok 2 - canvas not blank (${nonBg} non-background pixels, ${colours.size} colours)`);

  // 3. the contacts' colours where project() puts them, for grasps 0, 1 and the last
  const ks = [...new Set([0, 1, grasps.length - 1])].filter((k) => k >= 0 && k < grasps.length);
  if (ks.length === 0) console.log('ok 3 - # skipped: no grasp in the document');
  for (const k of ks) {
    const okSel = await page.evaluate((k) => window.fcgrasp.select(k), k);
    const sel = await page.evaluate(() => window.fcgrasp.selected());
    if (okSel === false || sel !== k) fail(`select(${k}) left selected() = ${sel}`);
    await frame();
    const P = grasps[k].positions;
    const px = await page.evaluate((P) => P.map((p) => window.fcgrasp.project(p)), P);
    img = await shot(`grasp_${k}.png`);
    for (let i = 0; i < 4; i++) {
      const [x, y] = px[i];
      if (!(x >= rect.x && x < rect.x + rect.w && y >= rect.y && y < rect.y + rect.h)) fail(`grasp ${k} contact ${i + 1} projects to (${x.toFixed(1)}, ${y.toFixed(1)}), outside the canvas`);
      // Contacts closer than a sphere's size to each other may hide one another: either colour counts.
      const crowd = [i, ...[0, 1, 2, 3].filter((j) => j !== i && Math.hypot(px[j][0] - x, px[j][1] - y) < 14)];
      if (!crowd.some((j) => colourNear(img, x, y, CONTACT[j]))) {
        const got = pixel(img, Math.round(x), Math.round(y));
        fail(`grasp ${k} contact ${i + 1}: colour ${CONTACT_HEX[i]} not found near (${x.toFixed(1)}, ${y.toFixed(1)}) (pixel there: rgb(${got.join(',')})); see ${path.join(out, `grasp_${k}.png`)}`);
      }
    }
    const rowSel = await page.evaluate(() => { const r = document.querySelector('#grasp-list .row.selected'); return r ? Number(r.dataset.index) : -1; });
    if (rowSel !== k) fail(`after select(${k}) the list's selected row is ${rowSel}`);
  }
  if (ks.length) console.log(`ok 3 - contact colours at the projected contacts of grasps ${ks.join(', ')}`);

  // keyboard: n selects the next grasp, p the previous
  if (grasps.length >= 2) {
    await page.evaluate(() => window.fcgrasp.select(0));
    await page.keyboard.press('n');
    const a = await page.evaluate(() => window.fcgrasp.selected());
    await page.keyboard.press('ArrowUp');
    const b = await page.evaluate(() => window.fcgrasp.selected());
    if (a !== 1 || b !== 0) fail(`keys: n gave ${a} (want 1), ArrowUp then gave ${b} (want 0)`);
  }

  // clicking a row selects its grasp; the checkboxes toggle without errors; the header shows the title
  if (grasps.length >= 3) {
    await page.evaluate(() => window.fcgrasp.select(0));
    await page.click('#grasp-list .row.grasp[data-index="2"]');
    const c = await page.evaluate(() => window.fcgrasp.selected());
    if (c !== 2) fail(`clicking row 3 selected ${c}`);
  }
  for (const id of ['show-normals', 'hand-meshes', 'show-hand', 'show-context']) {
    if (await page.$(`#${id}`)) { await page.click(`#${id}`); await frame(); await page.click(`#${id}`); await frame(); }
  }
  await page.click('#reset-view');
  await frame();
  const title = await page.evaluate(() => document.getElementById('title').textContent);
  if (typeof payload.title === 'string' && title !== payload.title) fail(`header shows ${JSON.stringify(title)}, the payload's title is ${JSON.stringify(payload.title)}`);
  if (problems.length) fail(problems[0]);

  // 4. the list holds the document's grasps in order (every page)
  if (grasps.length) {
    await page.evaluate(() => window.fcgrasp.select(0));
    const rows = [];
    for (let guard = 0; guard < 10000; guard++) {
      rows.push(...await page.evaluate(() => [...document.querySelectorAll('#grasp-list .row.grasp')].map((r) => ({
        index: Number(r.dataset.index), rank: r.querySelector('.rank').textContent, eps: r.querySelector('.eps').textContent,
        origin: r.querySelector('.origin').textContent }))));
      const more = await page.evaluate(() => { const b = document.getElementById('page-next'); if (!b || b.disabled) return false; b.click(); return true; });
      if (!more) break;
    }
    if (rows.length !== grasps.length) fail(`the list has ${rows.length} rows, the document ${grasps.length} grasps`);
    rows.forEach((r, i) => {
      const g = grasps[i];
      if (r.index !== i || r.rank !== String(i + 1)) fail(`list row ${i}: data-index ${r.index}, rank ${r.rank}`);
      if (r.eps !== g.epsilon.toPrecision(3)) fail(`list row ${i}: ε ${r.eps}, the document's ${g.epsilon.toPrecision(3)}`);
      if (g.origin !== undefined && r.origin !== String(g.origin)) fail(`list row ${i}: origin ${r.origin}, the document's ${g.origin}`);
    });
    for (let i = 1; i < grasps.length; i++) {
      const s = (g) => (typeof g.score === 'number' ? g.score : g.epsilon);
      if (s(grasps[i]) > s(grasps[i - 1]) + 1e-12) fail(`the document's grasps are not sorted by score at ${i}`);
    }
    console.log(`ok 4 - the list holds the ${rows.length} grasps in the document's order`);
  }

  // 5. the hand's drawn tips at p - r n
  if (expectHand) {
    const hand = payload.hand;
    if (!hand || !Array.isArray(hand.poses)) fail('--expect-hand: the payload has no hand');
    const r = hand.tip_radius;
    const checked = [];
    const hks = [...new Set([0, 1, grasps.length - 1, ...hand.poses.map((p, k) => (p ? k : -1)).filter((k) => k >= 0).slice(0, 1)])]
      .filter((k) => k >= 0 && k < grasps.length && hand.poses[k]);
    for (const k of hks) {
      const tips = await page.evaluate((k) => window.fcgrasp.tipCentres(k), k);
      if (!Array.isArray(tips) || tips.length !== 4) fail(`tipCentres(${k}) = ${JSON.stringify(tips)}`);
      const g = grasps[k];
      for (let i = 0; i < 4; i++) {
        const t = g.positions[i].map((c, a) => c - r * g.normals[i][a]);
        const d = Math.hypot(tips[i][0] - t[0], tips[i][1] - t[1], tips[i][2] - t[2]);
        if (!(d <= 1e-3)) fail(`grasp ${k} tip ${i + 1}: drawn at ${tips[i].map((c) => c.toFixed(4))}, ${(d * 1000).toFixed(2)} mm from p - r n`);
      }
      checked.push(k);
    }
    if (!checked.length) fail('--expect-hand: no grasp has a hand pose');
    await page.evaluate((k) => window.fcgrasp.select(k), checked[0]);
    await frame();
    await shot(`hand_${checked[0]}.png`);
    console.log(`ok 5 - hand tips within 1 mm of p - r n for grasps ${checked.join(', ')}`);
  }
  if (problems.length) fail(problems[0]);
  console.log(`PASS: ${html}`);
}

const timer = setTimeout(() => fail('timed out after 240 s'), 240000);
main().then(async () => { clearTimeout(timer); await browser.close(); process.exit(0); })
  .catch(async (e) => { console.log(`FAIL: ${String(e && e.message ? e.message : e).split('\n')[0]}`); try { await browser.close(); } catch {} process.exit(1); });
