// The breath studio in a real browser (issue 15 part 4): Debian's chromium driven by playwright-core,
// as tests/demo_browser_check.mjs does for the demo page. Serves ROOT over HTTP (/node_modules/ from
// NPM_DIR when ROOT has none), opens PAGE (the studio's index.html under ROOT) and checks:
//   - no page errors, console errors or failed requests; the runtime runs as WebAssembly SIMD128;
//   - the 3D view shows the whole character (not cut at any edge), lit (not dark);
//   - the deltas land on the right vertices in the right frame: with the skeleton in its bind
//     pose, three.js's own skinning of the written positions moves each breathing vertex by the
//     runtime's delta taken back into the glTF's frame (studio.json's frame), independently of the
//     baker's per-vertex maps;
//   - the chest-share slider (moved with input events, as a user does) changes the written
//     positions toward the chest: the upper half of the breathing region moves more at s = 1 than
//     at s = 0, the lower half less;
//   - a keyframe dragged with the mouse changes the exported .pnc there (sampled by the NATIVE
//     runtime, `pneuma-bake clip --sample`) by the drag and nowhere else, undo brings the first
//     export back byte for byte, and the export (also through the page's button, a download)
//     plays back natively equal to the page's own v(t), s(t) within the clip's stated tolerances;
//   - the exported .pnc loads back through the file input and plays what the native runtime samples;
//   - double-click adds a key, Delete removes it;
//   - a recording (CSV) loaded through the file input plays what the native importer makes of it;
//   - the character's own animation runs while it breathes: joint transforms change over time,
//     and so do the runtime's deltas;
//   - screenshots of the page and of the heat map (SHOT_DIR/studio_page.png, studio_heatmap.png).
// usage: node studio_browser_check.mjs ROOT PAGE NPM_DIR PNEUMA_BAKE SHOT_DIR [RECORDING.csv]
import {createServer} from 'http';
import {readFile, writeFile, stat, mkdtemp, rm} from 'fs/promises';
import {execFileSync} from 'child_process';
import {dirname, join, normalize, extname} from 'path';
import {tmpdir} from 'os';
import {chromium} from 'playwright-core';

const [root, pagePath, npmDir, bake, shotDir, recording] = process.argv.slice(2);
if (!root || !pagePath || !npmDir || !bake || !shotDir) {
  console.error('usage: node studio_browser_check.mjs ROOT PAGE NPM_DIR PNEUMA_BAKE SHOT_DIR [RECORDING.csv]');
  process.exit(2);
}
const types = {'.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.json': 'application/json',
               '.css': 'text/css', '.wasm': 'application/wasm', '.glb': 'model/gltf-binary', '.png': 'image/png'};
async function exists(p) { try { await stat(p); return true; } catch { return false; } }
const rootHasModules = await exists(join(root, 'node_modules', 'three'));
const server = createServer(async (req, res) => {
  const rel = normalize(decodeURIComponent(new URL(req.url, 'http://x').pathname)).replace(/^([/\\])+/, '');
  if (rel.startsWith('..')) { res.writeHead(403).end(); return; }
  const base = rel.startsWith('node_modules/') && !rootHasModules ? npmDir : root;
  try {
    const body = await readFile(join(base, rel));
    res.writeHead(200, {'Content-Type': types[extname(rel)] || 'application/octet-stream'}).end(body);
  } catch {
    res.writeHead(404).end('not found');
  }
});
await new Promise(ok => server.listen(0, '127.0.0.1', ok));
const url = `http://127.0.0.1:${server.address().port}/${pagePath}`;

const failures = [];
const fail = msg => { failures.push(msg); console.log('FAIL: ' + msg); };
const check = (ok, msg) => { if (!ok) fail(msg); return ok; };
const tmp = await mkdtemp(join(tmpdir(), 'pneuma-studio-'));
// The native runtime's samples of a .pnc: [time, v (file convention), s] rows.
async function nativeSamples(bytes, name, rate) {
  const file = join(tmp, name);
  await writeFile(file, bytes);
  const csv = execFileSync(bake, ['clip', '--sample', file, '--rate', String(rate)], {encoding: 'utf8', maxBuffer: 1 << 28});
  return csv.trim().split('\n').slice(1).map(l => l.split(',').map(Number));
}
async function clipInfo(bytes, name) {
  const file = join(tmp, name);
  await writeFile(file, bytes);
  return JSON.parse(execFileSync(bake, ['info', file], {encoding: 'utf8'})).clip;
}

const common = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
                '--disable-component-update', '--disable-sync', '--no-first-run'];
const glFlagSets = [[], ['--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
                    ['--use-gl=angle', '--use-angle=swiftshader-webgl', '--enable-unsafe-swiftshader']];
let done = false;
for (const gl of glFlagSets) {
  const profile = await mkdtemp(join(tmpdir(), 'pneuma-chromium-'));
  const ctx = await chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium', headless: true, args: [...common, ...gl], viewport: {width: 1400, height: 900},
    acceptDownloads: true, timeout: 30000});
  try {
    const page = ctx.pages()[0] || await ctx.newPage();
    const errors = [];
    page.on('pageerror', e => errors.push(String(e)));
    page.on('console', m => { if (m.type() === 'info' && m.text().startsWith('studio: ')) console.log(m.text());
                              if (m.type() === 'error' && !/favicon/.test(m.location().url || '')) errors.push(m.text()); });
    page.on('response', r => { if (r.status() >= 400 && !r.url().endsWith('/favicon.ico')) errors.push(`HTTP ${r.status()} for ${r.url()}`); });
    const t0 = Date.now();
    await page.goto(url, {waitUntil: 'load', timeout: 20000});
    await page.waitForFunction(() => window.pneumaStudio && (window.pneumaStudio.ready || window.pneumaStudio.error), null,
                               {timeout: 60000}).catch(() => {});
    const info = await page.evaluate(() => ({ready: window.pneumaStudio.ready, error: window.pneumaStudio.error,
      isa: window.pneumaStudio.isa, animations: window.pneumaStudio.animations, affected: window.pneumaStudio.affected,
      webgl: (() => { const g = document.createElement('canvas').getContext('webgl2'); return g ? g.getParameter(g.RENDERER) : null; })()}));
    console.log(`flags ${gl.join(' ') || '(common set)'}: WebGL ${info.webgl || 'unavailable'}; ready ${info.ready} in ${Date.now() - t0} ms` +
                (info.error ? ` (${info.error})` : ''));
    if (!info.webgl && gl !== glFlagSets[glFlagSets.length - 1]) continue;
    done = true;
    if (!check(info.ready, 'the studio did not start: ' + info.error)) break;
    console.log(`runtime: ${info.isa}; ${info.affected} breathing vertices; animations: ${info.animations.join(', ') || 'none'}`);
    check(info.isa === 'wasm_simd128', `the runtime runs ${info.isa}, not the SIMD128 kernels`);
    const studio = (fn, arg) => page.evaluate(fn, arg);
    const setSlider = (id, value) => page.locator('#' + id).evaluate((el, v) => {
      el.value = String(v);
      el.dispatchEvent(new Event('input', {bubbles: true}));
      el.dispatchEvent(new Event('change', {bubbles: true}));
    }, value);
    const frames = async n => { const f = await studio(() => window.pneumaStudio.frames); await page.waitForFunction(x => window.pneumaStudio.frames >= x, f + n); };

    // ---- The view: whole character, lit ------------------------------------------------------
    await page.waitForTimeout(500);
    const pixels = await page.evaluate(() => {
      const src = document.querySelector('#view canvas'), c = document.createElement('canvas');
      c.width = src.width; c.height = src.height;
      const g = c.getContext('2d');
      g.drawImage(src, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data, bg = [d[0], d[1], d[2]];
      let n = 0, top = c.height, bottom = -1, left = c.width, right = -1, lum = 0;
      for (let y = 0; y < c.height; ++y)
        for (let x = 0; x < c.width; ++x) {
          const i = 4 * (y * c.width + x);
          if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) <= 30) continue;
          ++n; lum += 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2];
          top = Math.min(top, y); bottom = Math.max(bottom, y); left = Math.min(left, x); right = Math.max(right, x);
        }
      return {w: c.width, h: c.height, share: n / (c.width * c.height), top, bottom, left, right, lum: n ? lum / n : 0};
    });
    console.log(`view ${pixels.w}x${pixels.h}: ${(100 * pixels.share).toFixed(1)}% drawn, rows ${pixels.top}..${pixels.bottom}, ` +
                `columns ${pixels.left}..${pixels.right}, mean luminance ${pixels.lum.toFixed(0)}`);
    check(pixels.share > 0.01 && pixels.bottom - pixels.top > 0.5 * pixels.h, 'the character fills less than half the view\'s height');
    check(pixels.top > 2 && pixels.bottom < pixels.h - 3 && pixels.left > 2 && pixels.right < pixels.w - 3,
          'the character (and floor) touch the edge of the view: not whole in frame');
    check(pixels.lum > 70, `the character is dark (mean luminance ${pixels.lum.toFixed(0)} of 255): not lit`);

    // ---- Keys mode, paused at the first inhale peak -------------------------------------------
    await page.locator('input[name=source][value=keys]').check();
    await studio(() => window.pneumaStudio.setPlaying(false));
    const keys0 = await studio(() => window.pneumaStudio.state().vKeys);
    const peak = keys0[1];
    await studio(t => window.pneumaStudio.seek(t), peak.t);
    await frames(2);

    // ---- Deltas in the right frame (bind pose, three.js skinning) ---------------------------
    const frame = await studio(() => window.pneumaStudio.frameCheck());
    console.log(`bind-pose world displacement vs the runtime's delta in the glTF frame: max error ${(1000 * frame.maxError).toFixed(4)} mm ` +
                `over ${frame.count} vertices (largest delta ${(1000 * frame.maxDelta).toFixed(2)} mm)`);
    check(frame.count > 0 && frame.maxError <= 1e-3 * frame.maxDelta + 1e-6,
          'the written positions, skinned by three.js at the bind pose, do not move the vertices by the runtime\'s deltas');

    // ---- Chest share: toward the chest ---------------------------------------------------------
    // Regions by standing height, from anthropometry (not from the bake): the chest band
    // 0.66..0.78 of the body's height (nipple line ~0.72), the stomach band 0.52..0.64 (navel ~0.60).
    const region = async share => {
      await setSlider('share', share);
      await frames(2);
      return studio(() => ({...window.pneumaStudio.probe(), s: window.pneumaStudio.state().s, v: window.pneumaStudio.state().v}));
    };
    const at0 = await region(0), at1 = await region(1);
    {
      const band = (p, lo, hi) => {
        const sel = p.height.map((h, j) => (h >= lo && h < hi ? j : -1)).filter(j => j >= 0);
        return {n: sel.length, mean: sel.reduce((a, j) => a + p.displacement[j], 0) / Math.max(1, sel.length)};
      };
      const c0 = band(at0, 0.66, 0.78), c1 = band(at1, 0.66, 0.78), b0 = band(at0, 0.52, 0.64), b1 = band(at1, 0.52, 0.64);
      console.log(`chest share slider: s ${at0.s.toFixed(2)} -> ${at1.s.toFixed(2)} at v = ${at0.v.toFixed(2)} L; mean written displacement ` +
                  `(mesh units) of the chest band (${c0.n} vertices) ${c0.mean.toExponential(3)} -> ${c1.mean.toExponential(3)}, ` +
                  `stomach band (${b0.n}) ${b0.mean.toExponential(3)} -> ${b1.mean.toExponential(3)}; chest : stomach ` +
                  `${(c0.mean / b0.mean).toFixed(2)} -> ${(c1.mean / b1.mean).toFixed(2)}`);
      check(at0.s < 0.05 && at1.s > 0.95, 'the slider did not set s');
      check(c0.n > 0 && b0.n > 0, 'no breathing vertices in the chest or stomach band');
      check(c1.mean > 1.2 * c0.mean, 'moving the chest share to 1 did not grow the chest band\'s displacement by 20%');
      check(c1.mean / b1.mean > 1.3 * (c0.mean / b0.mean), 'moving the chest share to 1 did not shift the displacement toward the chest');
    }
    // ---- The page's vertices against the native preview (vertex order, maps, skinning) -------
    {
      const obj = join(tmp, 'preview.obj');
      const manifest = await studio(() => fetch('studio.json').then(r => r.json()));
      const dir = join(root, dirname(pagePath));
      execFileSync(bake, ['preview', '--asset', join(dir, manifest.asset), '--character', join(dir, manifest.character),
                          '--s', String(at1.s), '--v', String(at1.v), '--out', obj]);
      const native = (await readFile(obj, 'utf8')).split('\n').filter(l => l.startsWith('v ')).flatMap(l => l.split(/\s+/).slice(1, 4).map(Number));
      const mine = await studio(() => window.pneumaStudio.worldVertices());
      let e = 0;
      for (let i = 0; i < Math.min(mine.length, native.length); ++i) e = Math.max(e, Math.abs(mine[i] - native[i]));
      console.log(`every vertex in the rest pose vs the native \`pneuma-bake preview\` at s = ${at1.s}, v = ${at1.v.toFixed(3)}: ` +
                  `${mine.length / 3} vertices, max |diff| ${(1000 * e).toFixed(4)} mm`);
      check(mine.length === native.length && e <= 2e-5, 'the page\'s breathing character differs from the native preview');
    }
    await setSlider('share', 0.5);

    // ---- Keyframes: drag, export, undo ---------------------------------------------------------
    const exportBytes = async () => Buffer.from(await studio(() => window.pneumaStudio.exportClip()), 'base64');
    const before = await exportBytes();
    const undoDepth = (await studio(() => window.pneumaStudio.state())).undo;
    const p = await studio(() => window.pneumaStudio.keyPosition('v', 1));
    await page.mouse.move(p.x, p.y);
    await page.mouse.down();
    await page.mouse.move(p.x, p.y - 15, {steps: 3});
    await page.mouse.move(p.x, p.y - 30, {steps: 3});
    await page.mouse.up();
    const keys1 = await studio(() => window.pneumaStudio.state().vKeys);
    const raise = keys1[1].value - keys0[1].value;
    console.log(`dragged v key 1 (t ${keys0[1].t.toFixed(2)} s) from ${keys0[1].value.toFixed(3)} L to ${keys1[1].value.toFixed(3)} L at t ${keys1[1].t.toFixed(2)} s`);
    check(raise > 0.05 && Math.abs(keys1[1].t - keys0[1].t) < 0.05, 'the mouse drag did not raise the key');
    const after = await exportBytes();
    const info1 = await clipInfo(after, 'after.pnc');
    const tol = info1.volume_curve.tolerance, stol = info1.share_curve ? info1.share_curve.tolerance : 0;
    const A = await nativeSamples(before, 'before.pnc', 100), B = await nativeSamples(after, 'after.pnc', 100);
    const k = Math.round(keys0[1].t * 100);
    const next = keys0[2].t, prev = keys0[0].t;
    let far = 0;
    for (let i = 0; i < Math.min(A.length, B.length); ++i)
      if (A[i][0] < prev - 0.3 || A[i][0] > next + 0.3) far = Math.max(far, Math.abs(B[i][1] - A[i][1]));
    console.log(`export after the drag, native samples: +${(B[k][1] - A[k][1]).toFixed(4)} L at the key (dragged +${raise.toFixed(4)}), ` +
                `max change away from its neighbours ${far.toFixed(4)} L (tolerance ${tol.toFixed(4)} L)`);
    check(Math.abs(B[k][1] - A[k][1] - raise) <= 2 * tol, 'the export does not follow the dragged key');
    check(far <= 2 * tol, 'the export changed away from the edited key');
    await page.keyboard.press('Control+z');
    const undone = await studio(() => window.pneumaStudio.state());
    check(Math.abs(undone.vKeys[1].value - keys0[1].value) < 1e-9 && undone.undo === undoDepth, 'undo did not restore the key');
    check(Buffer.compare(await exportBytes(), before) === 0, 'after undo the export differs from the first export');
    await page.keyboard.press('Control+Shift+z');
    check(Math.abs((await studio(() => window.pneumaStudio.state())).vKeys[1].value - keys1[1].value) < 1e-9, 'redo did not bring the edit back');

    // ---- Round trip: the native runtime plays the export as the page showed it ---------------
    const download = page.waitForEvent('download');
    await page.locator('#export').click();
    const file = join(shotDir, 'studio_export.pnc');
    await (await download).saveAs(file);
    const downloaded = await readFile(file);
    check(Buffer.compare(downloaded, after) === 0, 'the export button\'s download differs from the exported clip');
    {
      const N = await nativeSamples(downloaded, 'download.pnc', 1000);
      const page_vs = await studio(ts => window.pneumaStudio.trajectory(ts), N.map(r => r[0]));
      let ev = 0, es = 0;
      N.forEach((r, i) => { ev = Math.max(ev, Math.abs(r[1] - page_vs[i][0])); es = Math.max(es, Math.abs(r[2] - page_vs[i][1])); });
      console.log(`round trip at 1 kHz over ${N.length} samples: |v native - v page| <= ${ev.toFixed(5)} L (tolerance ${tol} L), ` +
                  `|s| <= ${es.toFixed(5)} (tolerance ${stol || 'none: constant share'})`);
      check(ev <= tol, 'the native playback of the export leaves the page\'s v(t) by more than the clip\'s tolerance');
      check(es <= (stol || 1e-6), 'the native playback of the export leaves the page\'s s(t) by more than the clip\'s tolerance');
    }

    // ---- The exported .pnc loads back through the file input and plays as the native runtime does
    {
      await page.locator('#file').setInputFiles(file);
      await page.waitForFunction(() => window.pneumaStudio.state().source === 'clip', null, {timeout: 20000});
      const N = await nativeSamples(downloaded, 'reload.pnc', 20);
      const st = await studio(() => window.pneumaStudio.state());
      const vs = await studio(ts => window.pneumaStudio.trajectory(ts), N.map(r => r[0]));
      let e = 0;
      N.forEach((r, i) => { if (r[0] < st.duration - 1e-6) e = Math.max(e, Math.abs(r[1] - vs[i][0]), Math.abs(r[2] - vs[i][1])); });
      console.log(`the export loaded as a .pnc: ${st.duration.toFixed(2)} s, plays the native samples within ${e.toExponential(2)}`);
      check(e <= 1e-5, 'the reloaded .pnc does not play what the native runtime samples');
      await page.locator('input[name=source][value=keys]').check();
    }

    // ---- Add and delete keys ---------------------------------------------------------------
    {
      const n0 = (await studio(() => window.pneumaStudio.state())).vKeys.length;
      const a = await studio(() => window.pneumaStudio.keyPosition('v', 2)), b = await studio(() => window.pneumaStudio.keyPosition('v', 3));
      await page.mouse.dblclick((a.x + b.x) / 2, (a.y + b.y) / 2);
      const n1 = (await studio(() => window.pneumaStudio.state())).vKeys.length;
      const q = await studio(() => window.pneumaStudio.keyPosition('v', 3));
      await page.mouse.click(q.x, q.y);
      await page.keyboard.press('Delete');
      const n2 = (await studio(() => window.pneumaStudio.state())).vKeys.length;
      console.log(`keys: ${n0} -> double-click ${n1} -> Delete ${n2}`);
      check(n1 === n0 + 1 && n2 === n0, 'double-click did not add a key or Delete did not remove it');
    }

    // ---- A recording through the file input ---------------------------------------------------
    if (recording) {
      await page.locator('#csv-rate').fill('100');
      await page.locator('#file').setInputFiles(recording);
      await page.waitForFunction(() => window.pneumaStudio.state().source === 'clip', null, {timeout: 20000});
      const st = await studio(() => window.pneumaStudio.state());
      const nativeClip = join(tmp, 'recording.pnc');
      execFileSync(bake, ['clip', recording, '--rate', '100', '--out', nativeClip, '--quiet']);
      const N = await nativeSamples(await readFile(nativeClip), 'recording_native.pnc', 10);
      const rest = (await clipInfo(await readFile(nativeClip), 'r.pnc')).rest_level_l;
      const vs = await studio(ts => window.pneumaStudio.trajectory(ts), N.map(r => r[0]));
      let e = 0;  // t = duration is t = 0 of the next loop on the page: left out
      N.forEach((r, i) => { if (r[0] < st.duration - 1e-6) e = Math.max(e, Math.abs(r[1] - rest - vs[i][0])); });
      console.log(`recording ${recording}: the page's import (wasm) vs the native pneuma-bake clip: ${N.length} samples, max |v diff| ${e.toExponential(2)} L; ` +
                  `clip ${st.duration.toFixed(1)} s`);
      check(e <= 1e-6, 'the page\'s import of the recording differs from the native importer\'s clip');
    }

    // ---- The walk runs while it breathes ------------------------------------------------------
    await studio(() => window.pneumaStudio.setPlaying(true));
    const s1 = await studio(() => ({bones: window.pneumaStudio.bones(), d: window.pneumaStudio.probe().displacement}));
    await page.waitForTimeout(700);
    const s2 = await studio(() => ({bones: window.pneumaStudio.bones(), d: window.pneumaStudio.probe().displacement}));
    {
      let bone = 0, delta = 0;
      s1.bones.forEach((x, i) => { bone = Math.max(bone, Math.abs(x - s2.bones[i])); });
      s1.d.forEach((x, i) => { delta = Math.max(delta, Math.abs(x - s2.d[i])); });
      console.log(`over 0.7 s of play: ${s1.bones.length / 7} bones, max change of a joint transform ${bone.toFixed(4)}; max change of a written delta ${delta.toExponential(3)}`);
      if (info.animations.length) check(bone > 1e-3, 'the character\'s own animation does not run (joint transforms unchanged)');
      else console.log('the character has no animation of its own: the walk check is not applicable');
      check(delta > 1e-6, 'the runtime\'s deltas do not change while playing');
    }

    // ---- Screenshots --------------------------------------------------------------------------
    check(errors.length === 0, 'page errors: ' + errors.join(' | '));
    await page.screenshot({path: join(shotDir, 'studio_page.png')});
    await page.locator('input[name=source][value=keys]').check();
    await studio(() => {
      const h = window.pneumaStudio, k = h.state().vKeys;
      h.setPlaying(false);
      h.seek(k.reduce((a, b) => (b.value > a.value ? b : a)).t);
    });
    await page.locator('#heat').check();
    await frames(3);
    // The heat map colours the character by |delta| on the blue (still) .. red ramp: at the
    // trajectory's highest inhale the breathing region shows the ramp's cyan to red, the still
    // extremities its dark blue, and the texture's white is gone.
    const heat = await page.evaluate(() => {
      const src = document.querySelector('#view canvas'), c = document.createElement('canvas');
      c.width = src.width; c.height = src.height;
      const g = c.getContext('2d');
      g.drawImage(src, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data, bg = [d[0], d[1], d[2]];
      let n = 0, warm = 0, cold = 0, white = 0;
      for (let i = 0; i < d.length; i += 4) {
        const [r, gg, b] = [d[i], d[i + 1], d[i + 2]];
        if (Math.abs(r - bg[0]) + Math.abs(gg - bg[1]) + Math.abs(b - bg[2]) <= 30) continue;
        if (Math.abs(r - gg) < 12 && Math.abs(gg - b) < 12) continue;  // the grey floor
        ++n;
        if (gg > 120 && gg > r + 10 && gg + 5 >= b || r > 170 && b < 110) ++warm;  // cyan, green, yellow, red
        if (b > r + 60 && b > gg + 20) ++cold;
        if (r > 200 && gg > 200 && b > 200) ++white;
      }
      return {n, warm: warm / n, cold: cold / n, white: white / n};
    });
    console.log(`heat map: of ${heat.n} character pixels ${(100 * heat.warm).toFixed(1)}% on the ramp's cyan..red, ` +
                `${(100 * heat.cold).toFixed(1)}% blue, ${(100 * heat.white).toFixed(1)}% white`);
    check(heat.warm > 0.1 && heat.cold > 0.05 && heat.white < 0.02, 'the heat map does not colour the character by |delta|');
    await page.screenshot({path: join(shotDir, 'studio_heatmap.png')});
    console.log(`screenshots: ${join(shotDir, 'studio_page.png')}, ${join(shotDir, 'studio_heatmap.png')}`);
    break;
  } finally {
    await ctx.close();
    await rm(profile, {recursive: true, force: true});
  }
}
server.close();
await rm(tmp, {recursive: true, force: true});
if (!done) fail('no chromium flag set gave WebGL');
console.log(failures.length ? `FAILED: ${failures.length} check(s)` : 'studio browser check: ok');
process.exit(failures.length ? 1 : 0);
