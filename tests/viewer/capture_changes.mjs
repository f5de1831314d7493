// Opens the viewer page on a scene with a change layer in headless Chromium and takes screenshots
// with the layer shown, hidden by its checkbox, and shown again. Writes OUT/*.png and
// OUT/report.json; the C++ test (viewer_test.cc, ViewerTest.ChangeLayer…) checks the pictures.
// Usage: node capture_changes.mjs --root DIR --out DIR [--chromium /usr/bin/chromium]
import { withViewerPage } from '../support/viewer_page.mjs';

await withViewerPage({ page: 'index.html', readyTimeoutMs: 90000 }, async (page, report, shot) => {
  report.shots = {};
  const take = async (name) => { report.shots[name] = await shot(name); };
  await take('all');
  await page.click('#layer-changes');
  await take('no_changes');
  await page.click('#layer-changes');
  await take('changes_again');
});
