// Opens the viewer page (ROOT/index.html) in headless Chromium and takes screenshots while it
// toggles layers through the page's checkboxes. Writes OUT/*.png and OUT/report.json; the C++
// test (viewer_test.cc) checks the pictures.
// Usage: node capture.mjs --root DIR --out DIR [--chromium /usr/bin/chromium]
import { withViewerPage } from '../support/viewer_page.mjs';

await withViewerPage({ page: 'index.html', readyTimeoutMs: 90000 }, async (page, report, shot) => {
  report.webgl = await page.evaluate(() => {
    const gl = document.querySelector('canvas').getContext('webgl2');
    const info = gl && gl.getExtension('WEBGL_debug_renderer_info');
    return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : String(gl && gl.getParameter(gl.RENDERER));
  });
  report.shots = {};
  const take = async (name) => { report.shots[name] = await shot(name); };
  // Each state is reached by clicking the page's checkboxes, as a person would.
  const click = (layer) => page.click(`#layer-${layer}`);
  await take('all');
  await click('grid');
  await take('no_grid');
  await click('grid');
  await click('cloud_rgb');
  await take('no_cloud');
  await click('cloud_labels');
  await take('labels');
  await click('cloud_labels');
  await click('cloud_rgb');
  await click('markers');
  await click('labels');
  await take('no_markers');
  await click('markers');
  await click('labels');
  await take('all_again');
});
