// Bundles and minifies the report viewer (three.js from its npm package + src/*.js) into
// crates/detumble/assets/report/viewer.min.js, which the crate embeds with include_str!, and
// copies three.js's licence beside it. Run after changing src/ or the three.js version:
//   npm ci --prefix tools/report && node tools/report/build.mjs
import * as esbuild from 'esbuild';
import { readFileSync, writeFileSync, copyFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const assets = join(here, '..', '..', 'crates', 'detumble', 'assets', 'report');
const three = JSON.parse(readFileSync(join(here, 'node_modules', 'three', 'package.json'), 'utf8'));
const out = join(assets, 'viewer.min.js');
await esbuild.build({
  entryPoints: [join(here, 'src', 'viewer.js')],
  bundle: true,
  minify: true,
  format: 'iife',
  target: ['es2020'],
  legalComments: 'none',
  outfile: out,
  banner: { js: `/* detumble report viewer; bundles three.js ${three.version} (MIT licence, three-LICENSE.txt) */` },
  logLevel: 'info',
});
const js = readFileSync(out, 'utf8');
// the bundle is inlined in a <script> element: it must not close it
if (/<\/script/i.test(js)) throw new Error('bundle contains "</script"');
if (/https?:\/\/[a-z0-9.-]+\.[a-z]{2,}/i.test(js)) {
  console.warn('note: the bundle mentions URLs (strings only; the page loads nothing)');
}
writeFileSync(out, js.endsWith('\n') ? js : js + '\n');
copyFileSync(join(here, 'node_modules', 'three', 'LICENSE'), join(assets, 'three-LICENSE.txt'));
console.log(`wrote ${out} (${js.length} bytes) and three-LICENSE.txt`);
