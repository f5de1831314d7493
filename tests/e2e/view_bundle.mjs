// Opens a bundle's own viewer (BUNDLE/index.html, the page strata-bundle writes beside map.glb) in
// headless Chromium, as a user opens it: the folder's index, which loads map.glb beside it by
// default. Takes a screenshot with every layer on, then one with each layer's checkbox clicked
// off (and clicks it back), and a last one with everything on again. Writes OUT/<name>.png and
// OUT/report.json; e2e_test.cc checks the pictures.
// Usage: node view_bundle.mjs --root BUNDLE --out DIR [--chromium /usr/bin/chromium]
import { withViewerPage } from '../support/viewer_page.mjs';

await withViewerPage({ page: '', readyTimeoutMs: 120000 }, async (page, report, shot) => {
  report.shots = [];
  const take = async (name) => { await shot(name); report.shots.push(name); };
  await take('all');
  // Each layer that is on: its checkbox clicked off, a picture, clicked back on.
  for (const t of report.toggles) {
    if (!t.checked) continue;
    await page.click(`#${t.id}`);
    await take(`without_${t.id.replace(/^layer-/, '')}`);
    await page.click(`#${t.id}`);
  }
  await take('all_again');
});
