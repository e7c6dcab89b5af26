// The breath studio page: wires the runtime (pneuma.mjs, WebAssembly), the clip tools
// (clip_tools.mjs: the importer of `pneuma-bake clip` and the .pnc writer), the 3D view
// (character_view.js), the trajectory (trajectory.js) and the timeline (timeline.js).
// Every frame: (v, s) from the trajectory at the playhead -> the runtime's pn_weights,
// pn_evaluate_sparse (positions and normals) and pn_pose -> the character's bind-pose attributes,
// under its own animation. window.pneumaStudio is the page's state for tests
// (tests/studio_browser_check.mjs).
import {loadRuntime} from './pneuma.mjs';
import {loadClipTools} from './clip_tools.mjs';
import {CharacterView} from './character_view.js';
import {Curve, History, keyEvents, sampleTrajectory, sinusoidKeys} from './trajectory.js';
import {Timeline} from './timeline.js';

const $ = id => document.getElementById(id);
const statusLine = $('status');
const say = (text, error = false) => { statusLine.textContent = text; statusLine.classList.toggle('error', error); };
const hook = window.pneumaStudio = {ready: false, error: null, frames: 0};
const EXPORT_RATE = 100, EXPORT_TOLERANCE_L = 0.005, EXPORT_SHARE_TOLERANCE = 0.005;

// Slider display: value -> text with its unit.
const FORMAT = {
  share: x => `${Math.round(100 * x)} % chest`, amplitude: x => `${x.toFixed(2)} L`, rate: x => `${x.toFixed(1)} /min`,
  ratio: x => `1 : ${x.toFixed(1)}`, length: x => `${x.toFixed(0)} s`, pose: x => `${x.toFixed(2)} ×`,
  gender: x => (x <= 0.01 ? 'male' : x >= 0.99 ? 'female' : `${Math.round(100 * x)} % female`),
};
// ratio: the slider is the exhale's duration per unit of inhale (1 : x); inhaleRatio = 1 / x.
const sliders = Object.fromEntries(Object.keys(FORMAT).map(k => [k, $(k)]));
const value = name => parseFloat(sliders[name].value);

async function fetchBytes(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`cannot load ${url}: HTTP ${r.status}`);
  return new Uint8Array(await r.arrayBuffer());
}

async function main() {
  const t0 = performance.now(), took = {};
  const manifest = await (await fetch('studio.json')).json();
  const [rt, tools] = await Promise.all([loadRuntime(), loadClipTools()]);
  took.modules = performance.now() - t0;
  const baked = rt.loadBaked(await fetchBytes(manifest.asset), manifest.asset_source);
  const mapBytes = await fetchBytes(manifest.maps.file);
  const maps = new Float32Array(mapBytes.buffer, mapBytes.byteOffset, mapBytes.byteLength / 4);
  if (maps.length !== 18 * baked.affectedCount) throw new Error(`studio_maps.bin has ${maps.length / 18} vertices, the asset ${baked.affectedCount}`);
  const view = new CharacterView($('view'));
  took.view = performance.now() - t0;
  view.resize();
  await view.load(manifest.character, manifest, maps, baked.affectedIndices, baked.hasNormals);
  took.character = performance.now() - t0;
  $('title').textContent = `${manifest.character_source} · ${manifest.asset_source} · runtime ${rt.isa}`;
  const {sMin, sMax, vMin, vMax} = baked.ranges;
  sliders.amplitude.max = String(Math.max(0.1, Math.min(-vMin, vMax)).toFixed(2));
  if (!baked.jointCount) {
    for (const k of ['pose', 'gender']) sliders[k].closest('label').classList.add('disabled');
    $('pose-hint').hidden = false;
  }
  // Heat map scale: the largest |delta| the trajectory reaches (sampled at 10 Hz), set when it changes.
  let heatScale = 1e-6;
  const rescaleHeat = () => {
    heatScale = 1e-6;
    for (let t = 0; t <= duration(); t += 0.1) {
      const [v, s] = at(t), d = baked.evaluateSparse(s, v);
      for (let j = 0; j < d.length; j += 3) heatScale = Math.max(heatScale, d[j] * d[j] + d[j + 1] * d[j + 1] + d[j + 2] * d[j + 2]);
    }
    heatScale = Math.sqrt(heatScale);
    $('legend-max').textContent = `${(1000 * heatScale).toFixed(1)} mm`;
  };

  // ---- The editable state --------------------------------------------------------------
  const state = {source: 'keys', v: new Curve(), s: new Curve([], 0.5), duration: 20, loop: true};
  const clips = [];  // loaded clips: {name, clip (runtime), samples for display}
  let clipIndex = -1, shareOverride = false, playing = true, time = 0;
  const history = new History();
  const snapshot = () => ({source: state.source, clipIndex, shareOverride, duration: state.duration, loop: state.loop,
                           v: state.v.toJSON(), s: state.s.toJSON(),
                           sliders: Object.fromEntries(Object.keys(sliders).map(k => [k, value(k)]))});
  const restore = snap => {
    Object.assign(state, {source: snap.source, duration: snap.duration, loop: snap.loop});
    clipIndex = snap.clipIndex;
    shareOverride = snap.shareOverride;
    state.v.setKeys(snap.v);
    state.s.setKeys(snap.s);
    for (const [k, x] of Object.entries(snap.sliders)) sliders[k].value = String(x);
    refresh();
  };
  const edit = () => history.push(snapshot());
  const generate = () => {
    const g = sinusoidKeys({amplitude: value('amplitude'), rateBpm: value('rate'), inhaleRatio: 1 / value('ratio'), seconds: value('length')});
    state.v.setKeys(g.keys);
    state.duration = g.duration;
  };
  const clip = () => (state.source === 'clip' && clipIndex >= 0 ? clips[clipIndex] : null);
  // The length of what plays: the clip's, or the keyed trajectory's (state.duration).
  const duration = () => (clip() ? clip().clip.duration : state.duration);
  // The trajectory at time t: [v (L, rest-relative), s], into `out` (the frame loop passes one
  // array it keeps, so a frame allocates nothing).
  const at = (t, out = [0, 0]) => {
    const c = clip();
    if (!c) {
      out[0] = state.v.evaluate(t);
      out[1] = Math.min(1, Math.max(0, state.s.evaluate(t)));
    } else {
      const o = c.clip.sample(t, state.loop);
      out[0] = o.v;
      out[1] = shareOverride ? value('share') : o.s;
    }
    return out;
  };

  const timeline = new Timeline($('timeline'), {
    vRange: [vMin, vMax],
    onEditStart: () => edit(),
    onChange: () => refresh(false),
    onEditEnd: () => refresh(),
    onScrub: t => { time = t; },
  });
  function refresh(redraw = true) {
    for (const k of Object.keys(sliders)) sliders[k].nextElementSibling.textContent = FORMAT[k](value(k));
    const c = clip();
    document.querySelectorAll('.gen').forEach(e => e.classList.toggle('disabled', !!c));
    document.querySelectorAll('input[name=source]').forEach(r => { r.checked = r.value === (c ? 'clip' : 'keys'); });
    $('loop').checked = state.loop;
    $('key-clip').disabled = !c;
    time = Math.min(time, duration());
    if (!redraw) return;  // a key being dragged: the timeline redraws itself, ranges stay put
    timeline.setModel({curves: {v: state.v, s: state.s}, duration: duration(), editable: !c, clip: c ? c.samples : null});
    if (!dragging) rescaleHeat();  // a slider being dragged: at its 'change'
  }

  // ---- Controls --------------------------------------------------------------------------
  let dragging = null;  // the slider being dragged: one undo step per drag
  for (const [name, el] of Object.entries(sliders)) {
    el.addEventListener('input', () => {
      if (dragging !== name) { edit(); dragging = name; }
      if (name === 'share') {
        if (clip()) shareOverride = true;
        else {  // shift every s key so that s at the playhead is the slider's value
          const shift = value('share') - state.s.evaluate(time);
          state.s.setKeys(state.s.keys.map(k => ({t: k.t, value: Math.min(1, Math.max(0, k.value + shift))})));
        }
      } else if (['amplitude', 'rate', 'ratio', 'length'].includes(name) && !clip()) {
        generate();
      }
      refresh();
    });
    el.addEventListener('change', () => { dragging = null; rescaleHeat(); });
  }
  document.querySelectorAll('input[name=source]').forEach(r => r.addEventListener('change', () => {
    edit();
    state.source = r.value === 'clip' && clipIndex >= 0 ? 'clip' : 'keys';
    refresh();
  }));
  $('loop').addEventListener('change', () => { edit(); state.loop = $('loop').checked; });
  $('heat').addEventListener('change', () => { view.setHeat($('heat').checked); $('legend').hidden = !$('heat').checked; });
  $('walk').addEventListener('change', () => { view.walking = $('walk').checked; });
  $('undo').addEventListener('click', () => { const s = history.undo(snapshot()); if (s) restore(s); });
  $('redo').addEventListener('click', () => { const s = history.redo(snapshot()); if (s) restore(s); });
  const setPlaying = p => { playing = p; $('play').textContent = p ? 'pause' : 'play'; };
  $('play').addEventListener('click', () => setPlaying(!playing));
  window.addEventListener('keydown', e => {
    if (e.target.tagName === 'INPUT' && e.target.type !== 'range' && e.target.type !== 'checkbox') return;
    if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === 'z') { e.preventDefault(); $(e.shiftKey ? 'redo' : 'undo').click(); }
    else if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === 'y') { e.preventDefault(); $('redo').click(); }
    else if (e.key === 'Delete' || e.key === 'Backspace') { if (timeline.deleteSelected()) e.preventDefault(); }
    else if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
  });

  // ---- Recordings and clips ---------------------------------------------------------------
  function addClip(bytes, name) {
    const c = rt.loadClip(bytes, name);
    const rate = 50, n = Math.floor(c.duration * rate) + 1, v = new Float32Array(n), s = new Float32Array(n);
    for (let i = 0; i < n; ++i) { const o = c.sample(i / rate, false); v[i] = o.v; s[i] = o.s; }
    c.sample(0, false);
    clips.push({name, clip: c, samples: {v, s, rate}});
    edit();
    clipIndex = clips.length - 1;
    state.source = 'clip';
    shareOverride = false;
    $('source-clip').disabled = false;
    $('clip-name').textContent = `${name} (${c.duration.toFixed(1)} s)`;
    time = 0;
    refresh();
    return c;
  }
  async function loadFile(file) {
    const bytes = new Uint8Array(await file.arrayBuffer());
    if (/\.pnc$/i.test(file.name)) {
      addClip(bytes, file.name);
      say(`clip ${file.name} loaded`);
      return;
    }
    const rate = parseFloat($('csv-rate').value);
    const out = tools.importRecording(bytes, file.name, rate > 0 ? {rate} : {});
    $('import-report').querySelector('pre').textContent = out.report;
    addClip(out.bytes, file.name);
    say(`recording ${file.name} imported (${out.bytes.length} bytes of .pnc)`);
  }
  $('file').addEventListener('change', () => {
    const f = $('file').files[0];
    if (f) loadFile(f).catch(e => say(`${f.name}: ${e.message}`, true));
  });
  // The clip as keys at its breath events (inhale and exhale onsets), s keyed every 2 s.
  $('key-clip').addEventListener('click', () => {
    const c = clip();
    if (!c) return;
    edit();
    const d = c.clip.duration, times = [0, ...c.clip.events.filter(e => e.kind !== 'sigh').map(e => e.time), d];
    state.v.setKeys([...new Set(times.map(t => +t.toFixed(3)))].map(t => ({t, value: c.clip.sample(t, false).v})));
    const sk = [];
    for (let t = 0; t <= d + 1e-9; t += Math.max(2, d / 50)) sk.push({t, value: shareOverride ? value('share') : c.clip.sample(t, false).s});
    state.s.setKeys(sk);
    state.source = 'keys';
    state.duration = d;
    refresh();
  });

  // ---- Export ----------------------------------------------------------------------------
  function exportClip() {
    const traj = sampleTrajectory(at, duration(), EXPORT_RATE);
    const n = traj.volume.length;
    const loopable = state.loop && Math.abs(traj.volume[0] - traj.volume[n - 1]) < EXPORT_TOLERANCE_L &&
                     Math.abs(traj.share[0] - traj.share[n - 1]) < EXPORT_SHARE_TOLERANCE;
    const c = clip();
    const events = c ? c.clip.events.filter(e => e.time <= traj.duration) : keyEvents(state.v, state.duration);
    return tools.clipFromSamples({rate: EXPORT_RATE, volume: traj.volume, share: traj.share, events, loopable,
                                  tolerance: EXPORT_TOLERANCE_L, shareTolerance: EXPORT_SHARE_TOLERANCE,
                                  source: c ? c.name : 'studio keys'}).bytes;
  }
  $('export').addEventListener('click', () => {
    try {
      const bytes = exportClip();
      const a = document.createElement('a');
      a.href = URL.createObjectURL(new Blob([bytes], {type: 'application/octet-stream'}));
      a.download = 'studio_breath.pnc';
      a.click();
      setTimeout(() => URL.revokeObjectURL(a.href), 1000);
      say(`exported studio_breath.pnc (${bytes.length} bytes, tolerance ${EXPORT_TOLERANCE_L} L)`);
    } catch (e) {
      say(`export: ${e.message}`, true);
    }
  });

  // ---- Start: the sinusoid from the sliders, s flat; the given clip playing when there is one.
  sliders.share.value = '0.5';
  generate();
  state.s.setKeys([{t: 0, value: value('share')}]);
  if (manifest.clip) addClip(await fetchBytes(manifest.clip), manifest.clip);
  history.undoStack.length = 0;
  refresh();
  for (const n of manifest.notes || []) console.info('studio: ' + n);

  // ---- The frame loop ----------------------------------------------------------------------
  let last = performance.now(), maxDelta = 0;
  const current = [0, 0];
  const readout = {t: $('r-t'), v: $('r-v'), s: $('r-s'), d: $('r-d')};
  view.renderer.setAnimationLoop(now => {
    const dt = Math.min(0.1, (now - last) / 1000);
    last = now;
    if (playing) {
      time += dt;
      if (time > duration()) {
        if (state.loop) time %= duration();
        else { time = duration(); setPlaying(false); }
      }
    }
    at(time, current);
    const v = current[0], s = current[1];
    const deltas = baked.evaluateSparse(s, v);
    let m2 = 0;
    for (let i = 0; i < deltas.length; i += 3) m2 = Math.max(m2, deltas[i] * deltas[i] + deltas[i + 1] * deltas[i + 1] + deltas[i + 2] * deltas[i + 2]);
    maxDelta = Math.sqrt(m2);
    const normals = baked.hasNormals ? baked.evaluateSparse(s, v, baked.basisCount, true) : null;
    view.apply(deltas, normals, heatScale);
    view.animate(dt, baked.jointCount ? baked.pose(s, v, value('gender'), value('pose')) : null);
    view.render();
    timeline.setTime(time);
    readout.t.textContent = `${time.toFixed(2)} s`;
    readout.v.textContent = `${v >= 0 ? '+' : ''}${v.toFixed(3)} L`;
    readout.s.textContent = `${(100 * s).toFixed(1)} % chest`;
    readout.d.textContent = `${(1000 * maxDelta).toFixed(1)} mm`;
    ++hook.frames;
  });

  // ---- The test hook -------------------------------------------------------------------------
  Object.assign(hook, {
    ready: true, isa: rt.isa, animations: view.animations, affected: baked.affectedCount, jointCount: baked.jointCount,
    heatScaleMm: 1000 * heatScale,
    state: () => {
      const snap = snapshot();
      return {time, v: current[0], s: current[1], maxDeltaMm: 1000 * maxDelta, playing, source: snap.source,
              duration: duration(), keysDuration: snap.duration, loop: snap.loop, sliders: snap.sliders, vKeys: snap.v, sKeys: snap.s,
              undo: history.undoStack.length};
    },
    setPlaying, seek: t => { time = t; },
    probe: () => view.probe(),
    worldVertices: () => view.withRestPose(() => view.worldPositions()).flatMap(p => [p.x, p.y, p.z]),
    frameCheck: () => view.frameCheck(baked.evaluateSparse(current[1], current[0])),
    bones: () => view.boneState(),
    trajectory: times => times.map(t => at(t)),
    keyPosition: (lane, i) => timeline.keyPosition(lane, i),
    exportClip: () => { let b = ''; for (const x of exportClip()) b += String.fromCharCode(x); return btoa(b); },
  });
  console.info(`studio: ready in ${(performance.now() - t0).toFixed(0)} ms (modules ${took.modules.toFixed(0)}, ` +
               `view ${took.view.toFixed(0)}, character ${took.character.toFixed(0)})`);
  say(`ready: ${baked.affectedCount} of ${baked.vertexCount} vertices breathe, ${baked.basisCount} bases, ` +
      `${view.animations.length ? 'animation ' + view.animations.join(', ') : 'no animation of its own'}`);
}

main().catch(e => {
  hook.error = String(e && e.stack || e);
  say(String(e && e.message || e), true);
  console.error(e);
});
