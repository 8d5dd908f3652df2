// node screenshot.mjs PAGE.html OUT.png [--grasp K] [--size 1200x800]
// Loads a report.html in the headless browser test_viewer.mjs uses, selects grasp K (default 0)
// and writes a screenshot of the whole page. Browser: $FCGRASP_CHROMIUM or chromium-headless-shell,
// chromium, chromium-browser on PATH; puppeteer-core from $FCGRASP_NODE_MODULES.
import { accessSync, constants, existsSync, mkdirSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const opt = (f, d) => { const i = args.indexOf(f); if (i < 0) return d; const v = args[i + 1]; args.splice(i, 2); return v; };
const k = Number(opt('--grasp', '0'));
const [w, h] = opt('--size', '1200x800').split('x').map(Number);
const [html, out] = args;
if (!html || !out || !existsSync(html)) { console.error('usage: node screenshot.mjs PAGE.html OUT.png [--grasp K] [--size WxH]'); process.exit(2); }

const isExec = (p) => { try { accessSync(p, constants.X_OK); return true; } catch { return false; } };
let browserPath = process.env.FCGRASP_CHROMIUM;
if (!browserPath) {
  const dirs = (process.env.PATH || '').split(path.delimiter).filter(Boolean).concat(['/usr/bin', '/usr/lib/chromium']);
  for (const n of ['chromium-headless-shell', 'chromium', 'chromium-browser']) {
    browserPath = dirs.map((d) => path.join(d, n)).find(isExec);
    if (browserPath) break;
  }
}
if (!browserPath) { console.error('screenshot.mjs: no browser (set FCGRASP_CHROMIUM)'); process.exit(1); }
const roots = [process.env.FCGRASP_NODE_MODULES, path.join(here, '..', '..', 'build', 'viewer', 'node_modules'), path.join(process.cwd(), 'node_modules')].filter(Boolean);
const root = roots.find((r) => existsSync(path.join(r, 'puppeteer-core')));
if (!root) { console.error(`screenshot.mjs: no puppeteer-core in ${roots.join(', ')} (build the viewer_bundle target)`); process.exit(1); }
const puppeteer = createRequire(path.join(path.resolve(root), 'noop.js'))('puppeteer-core');

const browser = await puppeteer.launch({
  executablePath: browserPath, headless: true,
  args: ['--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--use-gl=angle', '--ignore-gpu-blocklist', '--disable-dev-shm-usage'],
  defaultViewport: { width: w, height: h, deviceScaleFactor: 1 },
});
try {
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e.message || e)));
  await page.goto(pathToFileURL(path.resolve(html)).href, { waitUntil: 'load' });
  await page.waitForFunction(() => window.fcgrasp && window.fcgrasp.ready === true, { timeout: 60000 });
  if (errors.length) throw new Error(errors[0]);
  await page.evaluate((k) => { window.fcgrasp.select(k); window.fcgrasp.renderNow(); }, k);
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  mkdirSync(path.dirname(path.resolve(out)), { recursive: true });
  await page.screenshot({ path: out, type: 'png' });
  console.log(`screenshot.mjs: ${out} (${w}x${h}, grasp ${k})`);
} finally {
  await browser.close();
}
