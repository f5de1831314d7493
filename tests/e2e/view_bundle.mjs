// Opens a bundle's own viewer (BUNDLE/index.html, the page strata-bundle writes beside map.glb) in
// Debian's headless Chromium, driven by playwright-core (no browser is ever downloaded). This
// script serves BUNDLE on 127.0.0.1, refuses and records any other request, takes a screenshot
// with every layer on, then one with each layer's checkbox clicked off (and clicks it back), and
// a last one with everything on again. Writes OUT/<name>.png and OUT/report.json; e2e_test.cc
// checks the pictures.
// Usage: node view_bundle.mjs --root BUNDLE --out DIR [--chromium /usr/bin/chromium]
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
  // A folder's URL serves its index.html, as `python3 -m http.server` does.
  const file = join(root, path, path.endsWith('/') ? 'index.html' : '');
  served.push(path);
  if (req.method !== 'GET' || !file.startsWith(root + sep)) {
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

const profile = mkdtempSync(join(tmpdir(), 'strata-chromium-'));
const report = { origin, blocked: [], console: [], page_errors: [], shots: [] };
let context;
try {
  context = await chromium.launchPersistentContext(profile, {
    executablePath,
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
    viewport: { width: 960, height: 720 },
    deviceScaleFactor: 1,
  });
  const page = context.pages()[0] ?? await context.newPage();
  await page.route('**/*', (route) => {
    const url = route.request().url();
    if (url.startsWith(origin + '/')) return route.continue();
    report.blocked.push(url);
    return route.abort();
  });
  page.on('console', (m) => report.console.push(`${m.type()}: ${m.text()}`));
  page.on('pageerror', (e) => report.page_errors.push(String(e)));

  // The page as a user opens it: the folder's index, which loads map.glb beside it by default.
  await page.goto(`${origin}/`);
  await page.waitForSelector('body[data-ready="1"], body[data-error]', { timeout: 120000 });
  report.error = await page.evaluate(() => document.body.dataset.error ?? null);
  if (report.error) throw new Error(`viewer: ${report.error}`);
  report.status = await page.textContent('#status');
  report.layers = await page.evaluate(() => window.strataViewer.layers());
  report.toggles = await page.$$eval('#layers input', (boxes) =>
    boxes.map((b) => ({ id: b.id, checked: b.checked })));
  report.markers = await page.evaluate(() => window.strataViewer.markers());

  const shot = async (name) => {
    await page.evaluate(() => new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok))));
    await page.screenshot({ path: join(out, `${name}.png`) });
    report.shots.push(name);
  };
  await shot('all');
  // Each layer that is on: its checkbox clicked off, a picture, clicked back on.
  for (const t of report.toggles) {
    if (!t.checked) continue;
    await page.click(`#${t.id}`);
    await shot(`without_${t.id.replace(/^layer-/, '')}`);
    await page.click(`#${t.id}`);
  }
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
