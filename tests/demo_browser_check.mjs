// The demo page in a real browser (issue 8 part 3): Debian's chromium driven by playwright-core.
// Serves DEMO_DIR over HTTP (node's http module on 127.0.0.1, a free port; /node_modules/ from
// NPM_DIR when DEMO_DIR has none), opens index.html and checks:
//   - no page errors (uncaught exceptions) and no console errors;
//   - the 3D view loaded the GLB (window.pneumaView from view.js: loaded, morph targets, animation);
//   - the animation plays: the morph weights differ between two reads 0.5 s apart, and frames render;
//   - the WebGL canvas shows the character (pixels other than the background colour);
//   - every <img> decoded (naturalWidth > 0), the heat maps, the clip plot, the model's figures
//     and one calibrated weight plot (figure 12) per baked body are on the page;
//   - the breath studio, when the demo wrote one, is linked from the page;
// and saves a full-page screenshot PNG at SCREENSHOT and one of the 3D view beside it (_view.png).
// usage: node demo_browser_check.mjs DEMO_DIR NPM_DIR SCREENSHOT.png   (run from NPM_DIR, which
// holds playwright-core and three)
import {createServer} from 'http';
import {readFile, stat, mkdtemp, rm} from 'fs/promises';
import {join, normalize, extname} from 'path';
import {tmpdir} from 'os';
import {chromium} from 'playwright-core';

const [demoDir, npmDir, shot] = process.argv.slice(2);
if (!demoDir || !npmDir || !shot) {
  console.error('usage: node demo_browser_check.mjs DEMO_DIR NPM_DIR SCREENSHOT.png');
  process.exit(2);
}
const types = {'.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.json': 'application/json',
               '.svg': 'image/svg+xml', '.png': 'image/png', '.glb': 'model/gltf-binary', '.txt': 'text/plain'};
async function exists(p) { try { await stat(p); return true; } catch { return false; } }
const demoHasModules = await exists(join(demoDir, 'node_modules', 'three'));
const server = createServer(async (req, res) => {
  const url = decodeURIComponent(new URL(req.url, 'http://x').pathname);
  const rel = normalize(url).replace(/^([/\\])+/, '');
  if (rel.startsWith('..')) { res.writeHead(403).end(); return; }
  const root = rel.startsWith('node_modules/') && !demoHasModules ? npmDir : demoDir;
  try {
    const body = await readFile(join(root, rel || 'index.html'));
    res.writeHead(200, {'Content-Type': types[extname(rel)] || 'application/octet-stream'}).end(body);
  } catch {
    res.writeHead(404).end('not found');
  }
});
await new Promise(ok => server.listen(0, '127.0.0.1', ok));
const base = `http://127.0.0.1:${server.address().port}`;

// The flags of ../shared/TOOLCHAIN.md (playwright passes the fresh --user-data-dir itself, through
// launchPersistentContext). --disable-gpu leaves WebGL to SwiftShader, which Chromium only
// enables for WebGL with --enable-unsafe-swiftshader; each set is tried in turn.
const common = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
                '--disable-component-update', '--disable-sync', '--no-first-run'];
const glFlagSets = [[], ['--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
                    ['--use-gl=angle', '--use-angle=swiftshader-webgl', '--enable-unsafe-swiftshader']];

let failures = [];
const fail = msg => { failures.push(msg); console.log('FAIL: ' + msg); };
let result = null;
for (const gl of glFlagSets) {
  const profile = await mkdtemp(join(tmpdir(), 'pneuma-chromium-'));
  const ctx = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium', headless: true, args: [...common, ...gl],
    viewport: {width: 1200, height: 900}, timeout: 30000});
  try {
    const page = ctx.pages()[0] || await ctx.newPage();
    const pageErrors = [], consoleErrors = [];
    page.on('pageerror', e => pageErrors.push(String(e)));
    // Console errors, except the browser's own favicon request (the page names none).
    page.on('console', m => { if (m.type() === 'error' && !/favicon/.test(m.location().url || '')) consoleErrors.push(m.text()); });
    page.on('response', r => { if (r.status() >= 400 && !r.url().endsWith('/favicon.ico')) pageErrors.push(`HTTP ${r.status()} for ${r.url()}`); });
    const t0 = Date.now();
    await page.goto(base + '/index.html', {waitUntil: 'load', timeout: 20000});
    await page.waitForFunction(() => window.pneumaView && (window.pneumaView.loaded || window.pneumaView.error),
                               null, {timeout: 20000}).catch(() => {});
    const state = await page.evaluate(() => {
      const v = window.pneumaView || {};
      return {loaded: !!v.loaded, error: v.error || null, animations: v.animations || 0,
              morphTargetCount: v.morphTargetCount || 0, frames: v.frames || 0};
    });
    const webgl = await page.evaluate(() => {
      const c = document.createElement('canvas');
      const g = c.getContext('webgl2') || c.getContext('webgl');
      if (!g) return null;
      const d = g.getExtension('WEBGL_debug_renderer_info');
      return d ? g.getParameter(d.UNMASKED_RENDERER_WEBGL) : g.getParameter(g.RENDERER);
    });
    console.log(`flags ${gl.join(' ') || '(none beyond the common set)'}: WebGL ${webgl || 'unavailable'}; ` +
                `view loaded ${state.loaded}${state.error ? ' (' + state.error + ')' : ''} in ${Date.now() - t0} ms`);
    if (!webgl && gl !== glFlagSets[glFlagSets.length - 1]) continue;  // no WebGL: try the next flags
    result = {gl, webgl, state};
    if (pageErrors.length) fail('page errors: ' + pageErrors.join(' | '));
    if (consoleErrors.length) fail('console errors: ' + consoleErrors.join(' | '));
    if (!state.loaded) fail('the 3D view did not load the GLB: ' + (state.error || 'no pneumaView.loaded'));
    else {
      if (state.morphTargetCount < 1) fail('the GLB mesh has no morph targets');
      if (state.animations < 1) fail('the GLB has no animation');
      const w1 = await page.evaluate(() => window.pneumaView.weights()) || [];
      const f1 = await page.evaluate(() => window.pneumaView.frames);
      await page.waitForTimeout(500);
      const w2 = await page.evaluate(() => window.pneumaView.weights()) || [];
      const f2 = await page.evaluate(() => window.pneumaView.frames);
      let diff = 0;
      for (let i = 0; i < Math.min(w1.length, w2.length); ++i) diff = Math.max(diff, Math.abs(w1[i] - w2[i]));
      console.log(`morph targets ${state.morphTargetCount}, animations ${state.animations}; ` +
                  `max |weight change| over 0.5 s ${diff.toFixed(4)}; frames rendered in 0.5 s: ${f2 - f1}`);
      if (!(diff > 1e-4)) fail('the animation does not play: the morph weights did not change in 0.5 s');
      if (!(f2 > f1)) fail('no frames rendered in 0.5 s');
      // The canvas shows something other than the background (#eeeeff): the character.
      const drawn = await page.evaluate(() => {
        const src = document.querySelector('#view canvas');
        if (!src) return -1;
        const c = document.createElement('canvas');
        c.width = src.width, c.height = src.height;
        const g = c.getContext('2d');
        g.drawImage(src, 0, 0);
        const d = g.getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4)
          if (Math.abs(d[i] - 0xee) + Math.abs(d[i + 1] - 0xee) + Math.abs(d[i + 2] - 0xff) > 24) ++n;
        return n / (d.length / 4);
      });
      console.log(`3D view: ${(100 * drawn).toFixed(1)}% of the canvas pixels differ from the background`);
      if (!(drawn > 0.01)) fail('the 3D view canvas shows no character (' + drawn + ')');
    }
    // Images and plots.
    const imgs = await page.evaluate(() => Array.from(document.images).map(i => ({src: i.getAttribute('src'), ok: i.complete && i.naturalWidth > 0,
                                                                                    w: i.naturalWidth, cls: i.className})));
    const bad = imgs.filter(i => !i.ok);
    console.log(`${imgs.length} images, ${imgs.length - bad.length} decoded`);
    if (bad.length) fail('images not decoded: ' + bad.map(i => i.src).join(', '));
    const srcs = new Set(imgs.map(i => i.src));
    for (const want of ['default_heatmap_chest.png', 'default_heatmap_stomach.png', 'second_heatmap_chest.png',
                        'second_heatmap_stomach.png', 'clip.svg', 'model_report/fig12_weight_functions.svg',
                        'default_weights.svg', 'second_weights.svg'])
      if (!srcs.has(want)) fail('missing on the page: ' + want);
    const perCharacter = imgs.filter(i => i.cls === 'character-weights' && i.ok).length;
    console.log(`calibrated weight plots (figure 12 per baked body): ${perCharacter}`);
    if (perCharacter < 2) fail('expected a calibrated weight plot for each of the 2 baked bodies, found ' + perCharacter);
    // The breath studio (studio/, when the WebAssembly build made one) is linked from the page.
    if (await exists(join(demoDir, 'studio', 'index.html'))) {
      const href = await page.evaluate(() => { const a = document.getElementById('studio-link'); return a ? a.getAttribute('href') : null; });
      console.log(`breath studio link: ${href}`);
      if (href !== 'studio/index.html') fail('the page does not link the breath studio it wrote (studio/index.html)');
    }
    await page.screenshot({path: shot, fullPage: true});
    const viewShot = shot.replace(/\.png$/, '') + '_view.png';
    await page.locator('#view').screenshot({path: viewShot});
    console.log('screenshot: ' + shot + ' (the whole page), ' + viewShot + ' (the 3D view)');
    break;
  } finally {
    await ctx.close();
    await rm(profile, {recursive: true, force: true});
  }
}
server.close();
if (result && result.webgl) console.log(`WebGL flags that worked: ${result.gl.join(' ') || 'none beyond the common set'} (${result.webgl})`);
console.log(failures.length ? `FAILED: ${failures.length} check(s)` : 'browser check: ok');
process.exit(failures.length ? 1 : 0);
