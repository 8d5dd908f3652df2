// The viewer's build step: node build.mjs OUTDIR
// Writes OUTDIR/fcgrasp_viewer.js (src/main.js and three.js bundled by esbuild into one minified
// IIFE) and copies template.html to OUTDIR/report_template.html.
// Modules (esbuild, three) are resolved from, in order: $FCGRASP_NODE_MODULES, OUTDIR/node_modules,
// the current directory's node_modules, this folder's node_modules.
import { copyFileSync, existsSync, mkdirSync, readFileSync, statSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const outdir = path.resolve(process.argv[2] || path.join(here, 'dist'));
mkdirSync(outdir, { recursive: true });

const candidates = [process.env.FCGRASP_NODE_MODULES, path.join(outdir, 'node_modules'),
  path.join(process.cwd(), 'node_modules'), path.join(here, 'node_modules')].filter(Boolean);
const nodeModules = candidates.find((d) => existsSync(path.join(d, 'esbuild')) && existsSync(path.join(d, 'three')));
if (!nodeModules) {
  console.error(`build.mjs: no node_modules with esbuild and three among: ${candidates.join(', ')} (run npm ci)`);
  process.exit(1);
}
const require = createRequire(path.join(nodeModules, 'noop.js'));
const esbuild = require('esbuild');

const bundle = path.join(outdir, 'fcgrasp_viewer.js');
const three = JSON.parse(readFileSync(path.join(nodeModules, 'three', 'package.json'), 'utf8'));
await esbuild.build({
  entryPoints: [path.join(here, 'src', 'main.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: ['es2020', 'chrome90', 'firefox90', 'safari15'],
  outfile: bundle,
  nodePaths: [nodeModules],
  legalComments: 'none',
  banner: { js: `/* fcgrasp report viewer; three.js r${three.version.replace(/^0\./, '').replace(/\.\d+$/, '')} (MIT, see LICENSE beside this file) */` },
  logLevel: 'warning',
});
const text = readFileSync(bundle, 'utf8');
for (const bad of ['</script', '<!--', '/*FCGRASP_DATA*/']) {
  if (text.toLowerCase().includes(bad.toLowerCase())) {
    console.error(`build.mjs: the bundle contains ${bad}: it cannot be inlined in a <script> element`);
    process.exit(1);
  }
}
const template = readFileSync(path.join(here, 'template.html'), 'utf8');
for (const ph of ['/*FCGRASP_BUNDLE*/', '/*FCGRASP_DATA*/']) {
  if (template.split(ph).length !== 2) { console.error(`build.mjs: template.html must hold ${ph} exactly once`); process.exit(1); }
}
copyFileSync(path.join(here, 'template.html'), path.join(outdir, 'report_template.html'));
console.log(`build.mjs: ${bundle} (${statSync(bundle).size} bytes), ${path.join(outdir, 'report_template.html')}`);
