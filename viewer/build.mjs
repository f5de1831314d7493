// Builds the viewer page into a folder: index.html, viewer.css and viewer.js (three.js and the
// viewer bundled by esbuild, so nothing is fetched at view time). Same sources and package
// versions give the same bytes.
// Usage: node build.mjs --out DIR
import { build } from 'esbuild';
import { copyFileSync, mkdirSync, renameSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const at = process.argv.indexOf('--out');
if (at < 0 || !process.argv[at + 1]) {
  console.error('usage: node build.mjs --out DIR');
  process.exit(2);
}
const out = process.argv[at + 1];
mkdirSync(out, { recursive: true });
try {
  // Written beside the target and renamed, so a half-written viewer.js never stays in place.
  await build({
    entryPoints: [join(here, 'src/main.js')],
    bundle: true,
    format: 'esm',
    minify: true,
    legalComments: 'eof',
    target: ['es2020'],
    outfile: join(out, 'viewer.js.tmp'),
    logLevel: 'warning',
  });
  renameSync(join(out, 'viewer.js.tmp'), join(out, 'viewer.js'));
  copyFileSync(join(here, 'index.html'), join(out, 'index.html'));
  copyFileSync(join(here, 'src/viewer.css'), join(out, 'viewer.css'));
} catch (error) {
  console.error(`viewer build failed: ${error.message ?? error}`);
  process.exit(1);
}
