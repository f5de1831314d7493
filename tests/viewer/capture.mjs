// Opens the viewer page in Debian's headless Chromium (driven by playwright-core; no browser is
// ever downloaded), served from ROOT on 127.0.0.1 by this script, and takes screenshots while it
// toggles layers through the page's checkboxes. Writes OUT/*.png and OUT/report.json; the C++
// test (viewer_test.cc) checks the pictures.
// Usage: node capture.mjs --root DIR --out DIR [--chromium /usr/bin/chromium]
import { createRequire } from 'node:module';
import { createServer } from 'node:http';
import { mkdtempSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { extname, join, normalize, resolve, sep } from 'node:path';

const require = createRequire(new URL('../../viewer/package.json', import.meta.url));
const { chromium } = require('playwright-core');

function arg(name, fallback) {
  const at = process.argv.indexOf(name);
  return at >= 0 ? process.argv[at + 1] : fallback;
}
const root = resolve(arg('--root'));
const out = resolve(arg('--out'));
const executablePath = arg('--chromium', '/usr/bin/chromium');

const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css',
  '.glb': 'model/gltf-binary', '.png': 'image/png', '.json': 'application/json' };
const served = [];
const server = createServer((req, res) => {
  const path = normalize(decodeURIComponent(new URL(req.url, 'http://x').pathname));
  const file = join(root, path);
  served.push(path);
  if (req.method !== 'GET' || !(file === root || file.startsWith(root + sep))) {
    res.writeHead(403).end();
    return;
  }
  try {
    if (!statSync(file).isFile()) throw new Error('not a file');
    res.writeHead(200, { 'Content-Type': TYPES[extname(file)] ?? 'application/octet-stream',
      'Cache-Control': 'no-store' });
    res.end(readFileSync(file));
  } catch {
    res.writeHead(404).end();
  }
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const origin = `http://127.0.0.1:${server.address().port}`;

// The flags of the machine notes (.library/env/machines/cpp.md) and a new, empty profile.
const profile = mkdtempSync(join(tmpdir(), 'strata-chromium-'));
const report = { origin, blocked: [], console: [], page_errors: [], shots: {} };
let context;
try {
  context = await chromium.launchPersistentContext(profile, {
    executablePath,
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      // WebGL on the CPU: SwiftShader, which recent Chromium only enables on request.
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
    viewport: { width: 960, height: 720 },
    deviceScaleFactor: 1,
  });
  const page = context.pages()[0] ?? await context.newPage();
  // Only the local server may be reached: anything else is recorded and refused.
  await page.route('**/*', (route) => {
    const url = route.request().url();
    if (url.startsWith(origin + '/')) return route.continue();
    report.blocked.push(url);
    return route.abort();
  });
  page.on('console', (m) => report.console.push(`${m.type()}: ${m.text()}`));
  page.on('pageerror', (e) => report.page_errors.push(String(e)));

  await page.goto(`${origin}/index.html`);
  await page.waitForSelector('body[data-ready="1"], body[data-error]', { timeout: 90000 });
  report.error = await page.evaluate(() => document.body.dataset.error ?? null);
  if (report.error) throw new Error(`viewer: ${report.error}`);
  report.status = await page.textContent('#status');
  report.layers = await page.evaluate(() => window.strataViewer.layers());
  report.toggles = await page.$$eval('#layers input', (boxes) =>
    boxes.map((b) => ({ id: b.id, checked: b.checked })));
  report.markers = await page.evaluate(() => window.strataViewer.markers());
  report.webgl = await page.evaluate(() => {
    const gl = document.querySelector('canvas').getContext('webgl2');
    const info = gl && gl.getExtension('WEBGL_debug_renderer_info');
    return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : String(gl && gl.getParameter(gl.RENDERER));
  });

  const shot = async (name) => {
    await page.evaluate(() => new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok))));
    const path = join(out, `${name}.png`);
    await page.screenshot({ path });
    report.shots[name] = path;
  };
  // Each state is reached by clicking the page's checkboxes, as a person would.
  const click = (layer) => page.click(`#layer-${layer}`);
  await shot('all');
  await click('grid');
  await shot('no_grid');
  await click('grid');
  await click('cloud_rgb');
  await shot('no_cloud');
  await click('cloud_labels');
  await shot('labels');
  await click('cloud_labels');
  await click('cloud_rgb');
  await click('markers');
  await click('labels');
  await shot('no_markers');
  await click('markers');
  await click('labels');
  await shot('all_again');
  report.toggles_after = await page.$$eval('#layers input', (boxes) =>
    boxes.map((b) => ({ id: b.id, checked: b.checked })));
} catch (error) {
  report.failure = String(error.message ?? error);
} finally {
  if (context) await context.close();
  server.close();
  rmSync(profile, { recursive: true, force: true });
  report.served = served;
  writeFileSync(join(out, 'report.json'), JSON.stringify(report, null, 1));
}
if (report.failure) {
  console.error(report.failure);
  process.exit(1);
}
