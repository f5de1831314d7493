// What the viewer tests share: serve a folder on 127.0.0.1, open a page of it in Debian's
// headless Chromium driven by playwright-core (no browser is ever downloaded), refuse and record
// any request that leaves the local server, wait until the viewer says it is ready, then hand the
// page to the caller's script; always write OUT/report.json, exit 1 on a failure.
// Used by tests/viewer/capture.mjs and tests/e2e/view_bundle.mjs.
import { createRequire } from 'node:module';
import { createServer } from 'node:http';
import { mkdtempSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { extname, join, normalize, resolve, sep } from 'node:path';

const require = createRequire(new URL('../../viewer/package.json', import.meta.url));
const { chromium } = require('playwright-core');

// The value after `name` on the command line, or `fallback`.
export function arg(name, fallback) {
  const at = process.argv.indexOf(name);
  return at >= 0 ? process.argv[at + 1] : fallback;
}

const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css',
  '.glb': 'model/gltf-binary', '.png': 'image/png', '.json': 'application/json' };

// Serves `root` (a folder's URL serves its index.html, as `python3 -m http.server` does) and
// records every path asked for in `served`.
async function serve(root, served) {
  const server = createServer((req, res) => {
    const path = normalize(decodeURIComponent(new URL(req.url, 'http://x').pathname));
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
  return server;
}

// Opens `page` (a path under --root) and runs `script(page, report, shot)`, where
// `shot(name)` saves OUT/<name>.png after two animation frames and returns its path.
// `report` starts with the viewer's status, layers, toggles and markers.
export async function withViewerPage({ page: pagePath, readyTimeoutMs }, script) {
  const root = resolve(arg('--root'));
  const out = resolve(arg('--out'));
  const executablePath = arg('--chromium', '/usr/bin/chromium');
  const served = [];
  const server = await serve(root, served);
  const origin = `http://127.0.0.1:${server.address().port}`;
  // The flags of the machine notes (.library/env/machines/cpp.md) and a new, empty profile.
  const profile = mkdtempSync(join(tmpdir(), 'strata-chromium-'));
  const report = { origin, blocked: [], console: [], page_errors: [] };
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

    await page.goto(`${origin}/${pagePath}`);
    await page.waitForSelector('body[data-ready="1"], body[data-error]', { timeout: readyTimeoutMs });
    report.error = await page.evaluate(() => document.body.dataset.error ?? null);
    if (report.error) throw new Error(`viewer: ${report.error}`);
    report.status = await page.textContent('#status');
    report.layers = await page.evaluate(() => window.strataViewer.layers());
    report.toggles = await toggles(page);
    report.markers = await page.evaluate(() => window.strataViewer.markers());
    const shot = async (name) => {
      await page.evaluate(() => new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok))));
      const path = join(out, `${name}.png`);
      await page.screenshot({ path });
      return path;
    };
    await script(page, report, shot);
    report.toggles_after = await toggles(page);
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
}

// The layer checkboxes and whether each is checked.
function toggles(page) {
  return page.$$eval('#layers input', (boxes) => boxes.map((b) => ({ id: b.id, checked: b.checked })));
}
