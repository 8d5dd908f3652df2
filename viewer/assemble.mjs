// node assemble.mjs TEMPLATE BUNDLE PAYLOAD.json OUT.html
// Exactly the substitution fcgrasp does natively: both placeholders are located in the template
// first, then the template is spliced, so neither the bundle nor the payload is ever searched for a
// placeholder; the payload's JSON is written with every "</" as "<\/" and every "<!--" as
// "\u003c!--" (both still valid JSON: "<" only occurs inside JSON strings), so no text in it can
// end the <script> element or put the HTML tokenizer into its script-escape states.
import { readFileSync, writeFileSync } from 'node:fs';

const [templatePath, bundlePath, payloadPath, outPath] = process.argv.slice(2);
if (!outPath) {
  console.error('usage: node assemble.mjs TEMPLATE BUNDLE PAYLOAD.json OUT.html');
  process.exit(2);
}
export function assemble(template, bundle, payloadJson) {
  const B = '/*FCGRASP_BUNDLE*/';
  const D = '/*FCGRASP_DATA*/';
  const ib = template.indexOf(B);
  const id = template.indexOf(D);
  if (ib < 0 || id < 0) throw new Error('template lacks a placeholder');
  // "<" occurs in JSON only inside strings, where both escapes are valid JSON.
  const data = payloadJson.split('</').join('<\\/').split('<!--').join('\\u003c!--');
  const parts = [[ib, B.length, bundle], [id, D.length, data]].sort((a, b) => a[0] - b[0]);
  let out = '';
  let at = 0;
  for (const [pos, len, text] of parts) { out += template.slice(at, pos) + text; at = pos + len; }
  return out + template.slice(at);
}
const payload = readFileSync(payloadPath, 'utf8');
JSON.parse(payload); // fail early on a broken payload
writeFileSync(outPath, assemble(readFileSync(templatePath, 'utf8'), readFileSync(bundlePath, 'utf8'), payload));
