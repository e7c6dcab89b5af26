// The runtime's tests on its WebAssembly build, under node, through the ES module wrapper
// (runtime/wasm/pneuma.mjs) as a page uses it:
//   - struct layouts the wrapper writes by offset match the C structs (sizeof);
//   - the golden v1 asset and clip decode to their recorded values (tests/data);
//   - evaluation (weights, sparse, dense onto rest, normals, LOD prefixes) on both wasm kernel
//     sets, SIMD128 and scalar, against the NATIVE scalar reference on the same assets
//     (pneuma_wasm_fixtures wrote both), within tests/test_simd.cpp's stated bound; pose
//     quaternions and the NPC player (procedural, clip, crossfade) against native too;
//   - bad assets and clips are refused with the right code, nothing is left half loaded;
//   - per-frame calls allocate nothing (no wasm allocation, the same views, memory unchanged);
//   - the clip tools module (baker_core's importer and the keyed-samples export) gives the
//     native `pneuma-bake clip` bytes for the same inputs.
// usage: node runtime_test.mjs WEB_DIR TEST_DATA_DIR FIXTURES_DIR
import {readFileSync} from 'fs';
import {join} from 'path';
import {pathToFileURL} from 'url';

const [webDir, dataDir, fixDir] = process.argv.slice(2);
if (!webDir || !dataDir || !fixDir) {
  console.error('usage: node runtime_test.mjs WEB_DIR TEST_DATA_DIR FIXTURES_DIR');
  process.exit(2);
}
const {loadRuntime, PneumaError, BREATH_PARAM_FIELDS} = await import(pathToFileURL(join(webDir, 'pneuma.mjs')));
const {loadClipTools} = await import(pathToFileURL(join(webDir, 'clip_tools.mjs')));
const rt = await loadRuntime({wasmBinary: readFileSync(join(webDir, 'pneuma_runtime.wasm'))});
const tools = await loadClipTools({wasmBinary: readFileSync(join(webDir, 'clip_tools.wasm'))});
const fixtures = JSON.parse(readFileSync(join(fixDir, 'fixtures.json'), 'utf8'));
const floats = name => { const b = readFileSync(join(fixDir, name)); return new Float32Array(b.buffer, b.byteOffset, b.byteLength / 4); };
const doubles = name => { const b = readFileSync(join(fixDir, name)); return new Float64Array(b.buffer.slice(b.byteOffset, b.byteOffset + b.byteLength)); };

let failures = 0, checks = 0;
const check = (ok, what) => { ++checks; if (!ok) { ++failures; console.log('FAIL: ' + what); } };
const maxDiff = (a, b, n = a.length) => { let e = 0; for (let i = 0; i < n; ++i) e = Math.max(e, Math.abs(a[i] - b[i])); return e; };
const section = name => console.log(`-- ${name}`);

section('layout');
check(rt.sizeof('params') === 4 * BREATH_PARAM_FIELDS.length, `pn_breath_params is ${rt.sizeof('params')} bytes, the wrapper writes ${BREATH_PARAM_FIELDS.length} fields`);
check(rt.sizeof('clipInfo') === 64, 'pn_clip_info is 64 bytes');
check(rt.sizeof('evalJob') === 36, 'pn_eval_job is 9 four-byte fields in wasm32');
check(rt.sizeof('cursor') === 24 && rt.sizeof('npc') <= 128, 'cursor 24 bytes, NPC state at most 128');
check(rt.sizeof('output') === 20 && rt.sizeof('event') === 8, 'pn_breath_output 20 bytes, pn_breath_event 8');

section('kernel sets');
const isas = ['scalar'];
if (rt.isaSupported('wasm_simd128')) isas.push('wasm_simd128');
console.log(`active: ${rt.isa}; tested: ${isas.join(', ')}`);
check(rt.isaSupported('scalar') && !rt.isaSupported('avx2'), 'scalar supported, x86 sets not in a wasm build');
check(isas.length === 1 || rt.isa === 'wasm_simd128', 'detection picks SIMD128 when built with it');

section('golden v1 .pnb');
{
  const bytes = readFileSync(join(dataDir, 'golden_v1.pnb'));
  check(bytes.readUInt32LE(4) === 1, 'golden file is version 1');
  const g = rt.loadBaked(bytes, 'golden_v1.pnb');
  check(g.vertexCount === 300 && g.basisCount === 4 && g.jointCount === 2, 'golden counts 300 / 4 / 2');
  const lines = readFileSync(join(dataDir, 'golden_v1_expected.txt'), 'utf8').trim().split('\n');
  const points = [[0, -1], [0.25, 0.5], [0.8, 2], [1, 3]];
  for (const isa of isas) {
    rt.setIsa(isa);
    let worst = 0;
    points.forEach(([s, v], i) => {
      const want = lines[i].trim().split(/\s+/).map(Number);
      check(want[0] === 3 * g.affectedCount, `golden line ${i} has affected x 3 values`);
      worst = Math.max(worst, maxDiff(g.evaluateSparse(s, v), want.slice(1)));
    });
    console.log(`${isa}: golden deltas max |diff| ${worst.toExponential(2)} m (bound 1e-7)`);
    check(worst <= 1e-7, `${isa}: golden v1 deltas within 1e-7 m`);
  }
  rt.setIsa('auto');
  g.free();
}

section('golden v1 .pnc');
{
  const c = rt.loadClip(readFileSync(join(dataDir, 'golden_clip_v1.pnc')), 'golden_clip_v1.pnc');
  check(c.duration === 8 && c.events.length === 5 && c.events[3].kind === 'sigh' && c.hasShare, 'golden clip header and events');
  check(c.metadata.generator === 'golden', 'golden clip metadata');
  const rows = readFileSync(join(dataDir, 'golden_clip_v1_expected.txt'), 'utf8').trim().split('\n').map(l => l.trim().split(/\s+/).map(Number));
  let worst = 0;
  for (const [t, v, s] of rows) {
    const o = c.sample(t, false);
    worst = Math.max(worst, Math.abs(o.v + o.rest - v), Math.abs(o.s - s));
  }
  console.log(`golden clip: ${rows.length} samples, max |diff| ${worst.toExponential(2)} (bound 1e-6)`);
  check(rows.length === 81 && worst <= 1e-6, 'golden clip samples within 1e-6');
  c.free();
}

section('evaluation against the native scalar reference');
{
  const agreement = {};
  for (const e of fixtures.evaluation) {
    const a = rt.loadBaked(readFileSync(join(fixDir, e.asset)), e.asset);
    check(a.affectedCount === e.affected && a.vertexCount === e.vertices, `${e.asset}: counts`);
    const exp = floats(e.expected), A = e.affected, N = e.vertices, M = e.bases;
    a.setRest(floats(e.rest));
    for (const isa of isas) {
      rt.setIsa(isa);
      let worst = 0, worstRatio = 0;
      for (const c of e.cases) {
        let o = c.offset;
        const w = exp.subarray(o, o += M), sp = exp.subarray(o, o += 3 * A), nn = exp.subarray(o, o += 3 * A), de = exp.subarray(o, o += 3 * N);
        const ew = maxDiff(a.weights(c.s, c.v), w);
        const es = maxDiff(a.evaluateSparse(c.s, c.v, c.k), sp);
        const en = maxDiff(a.evaluateSparse(c.s, c.v, c.k, true), nn);
        const ed = maxDiff(a.evaluate(c.s, c.v, c.k), de);
        const bound = c.bound;
        check(ew <= 1e-6 * Math.max(1, ...Array.from(w, Math.abs)), `${isa} ${e.asset} s=${c.s} v=${c.v}: weights`);
        check(es <= bound, `${isa} ${e.asset} s=${c.s} v=${c.v} k=${c.k}: sparse ${es} > ${bound}`);
        check(ed <= bound + 1.3e-6, `${isa} ${e.asset} s=${c.s} v=${c.v} k=${c.k}: dense ${ed}`);
        check(en <= 100 * bound, `${isa} ${e.asset} s=${c.s} v=${c.v} k=${c.k}: normals ${en}`);
        worst = Math.max(worst, es, ed, en);
        worstRatio = Math.max(worstRatio, es / bound);
      }
      agreement[isa] = Math.max(agreement[isa] || 0, worst);
    }
    rt.setIsa('auto');
    a.free();
  }
  for (const isa of isas)
    console.log(`${isa} vs native scalar: max |diff| ${agreement[isa].toExponential(2)} m over ${fixtures.evaluation.length} assets ` +
                '(affected 0..1000, int16 and float32, k = M, 3, 0; sparse, dense onto rest, normals)');
  // SIMD128 keeps the scalar order of operations (multiply, then add): the same bits.
  if (isas.includes('wasm_simd128')) {
    const e = fixtures.evaluation[fixtures.evaluation.length - 1];
    const a = rt.loadBaked(readFileSync(join(fixDir, e.asset)), e.asset);
    rt.setIsa('scalar');
    const ref = a.evaluateSparse(0.4, 1.3).slice();
    rt.setIsa('wasm_simd128');
    const simd = a.evaluateSparse(0.4, 1.3);
    rt.setIsa('auto');
    check(maxDiff(ref, simd) === 0, 'SIMD128 equals wasm scalar bit for bit');
    console.log(`SIMD128 vs wasm scalar on ${e.affected} affected vertices: max |diff| ${maxDiff(ref, simd)}`);
    a.free();
  }
}

section('pose');
{
  const p = fixtures.pose;
  const a = rt.loadBaked(readFileSync(join(fixDir, p.asset)), p.asset);
  check(JSON.stringify(a.jointNames) === JSON.stringify(p.joints), 'joint names');
  check(a.findJoint(p.joints[1]) === 1 && a.findJoint('no such joint') === -1, 'find joint by name');
  const exp = floats(p.expected);
  let worst = 0;
  for (const c of p.cases) worst = Math.max(worst, maxDiff(a.pose(0.5, c.v, c.gender, c.intensity), exp.subarray(c.offset, c.offset + 4 * a.jointCount)));
  console.log(`pose quaternions vs native: max |diff| ${worst.toExponential(2)} (${p.cases.length} cases, bound 1e-6)`);
  check(worst <= 1e-6, 'pose quaternions within 1e-6 of native');
  a.free();
}

section('NPC playback (procedural, clip, crossfade)');
{
  const clip = rt.loadClip(readFileSync(join(dataDir, 'golden_clip_v1.pnc')), 'golden_clip_v1.pnc');
  for (const n of fixtures.npc) {
    const params = rt.breathParams(n.state);
    const npc = rt.npc(n.seed);
    npc.chestShare = 0.2;
    npc.chestShareWeight = n.share_weight;
    if (n.clip) npc.playClip(clip, 1.5, 0, true);
    const exp = floats(n.expected);
    let wv = 0, ws = 0, masks = 0;
    for (let f = 0; f < exp.length / 4; ++f) {
      if (n.clip && f === 600) npc.playProcedural(0.8);
      const o = npc.update(1 / 60, params);
      wv = Math.max(wv, Math.abs(o.v - exp[4 * f]));
      ws = Math.max(ws, Math.abs(o.s - exp[4 * f + 1]), Math.abs(o.poseIntensity - exp[4 * f + 2]));
      if (o.eventMask !== exp[4 * f + 3]) ++masks;
    }
    console.log(`npc ${n.expected}: max |v diff| ${wv.toExponential(2)} L, |s diff| ${ws.toExponential(2)}, event masks differing: ${masks}`);
    check(wv <= 1e-5 && ws <= 1e-5 && masks === 0, `${n.expected}: NPC output matches native (1e-5, events exact)`);
    npc.free();
    params.free();
  }
  clip.free();
}

section('bad assets refused');
{
  const good = readFileSync(join(dataDir, 'golden_v1.pnb'));
  const goodClip = readFileSync(join(dataDir, 'golden_clip_v1.pnc'));
  const reseal = b => { b.writeUInt32LE(rt.crc32(b.subarray(32)), 24); return b; };
  const variants = [
    ['empty', Buffer.alloc(0), 'PN_ERROR_TRUNCATED'],
    ['header only', good.subarray(0, 32), 'PN_ERROR_TRUNCATED'],
    ['one byte short', good.subarray(0, good.length - 1), 'PN_ERROR_TRUNCATED'],
    ['bad magic', (b => (b[0] ^= 1, b))(Buffer.from(good)), 'PN_ERROR_BAD_MAGIC'],
    ['version 99', (b => (b.writeUInt32LE(99, 4), b))(Buffer.from(good)), 'PN_ERROR_UNSUPPORTED_VERSION'],
    ['payload bit flip', (b => (b[b.length - 7] ^= 0x10, b))(Buffer.from(good)), 'PN_ERROR_CHECKSUM'],
    ['section offset off by 4 (resealed)', reseal((b => (b.writeUInt32LE(b.readUInt32LE(40) + 4, 40), b))(Buffer.from(good))), 'PN_ERROR_BAD_SECTION'],
    ['a clip given as an asset', goodClip, 'PN_ERROR_BAD_MAGIC'],
  ];
  for (const [what, bytes, want] of variants) {
    let got = 'PN_OK', message = '';
    try { rt.loadBaked(bytes, 'hero.pnb').free(); } catch (e) { got = e instanceof PneumaError ? e.codeName : String(e); message = e.message; }
    check(got === want, `.pnb ${what}: ${got}, expected ${want}`);
    check(got === 'PN_OK' || message.startsWith('hero.pnb: '), `.pnb ${what}: the error names the file (${message})`);
  }
  const clipVariants = [
    ['truncated', goodClip.subarray(0, goodClip.length - 16), 'PN_ERROR_TRUNCATED'],
    ['payload bit flip', (b => (b[100] ^= 4, b))(Buffer.from(goodClip)), 'PN_ERROR_CHECKSUM'],
    ['an asset given as a clip', good, 'PN_ERROR_BAD_MAGIC'],
  ];
  for (const [what, bytes, want] of clipVariants) {
    let got = 'PN_OK';
    try { rt.loadClip(bytes, 'idle.pnc').free(); } catch (e) { got = e.codeName || String(e); }
    check(got === want, `.pnc ${what}: ${got}, expected ${want}`);
  }
  // Misaligned bytes: the C loader itself refuses them (the wrapper always aligns).
  const p = rt.alloc(good.length + 16);
  rt.m.HEAPU8.set(good, p + 4);
  const baked = rt.alloc(rt.sizeof('baked'));
  check(rt.m._pn_baked_load(p + 4, good.length, baked) === 12, 'misaligned bytes: PN_ERROR_MISALIGNED');
  check(rt.m._pn_baked_load(0, good.length, baked) === 1, 'null bytes: PN_ERROR_NULL_ARGUMENT');
  rt.free(baked);
  rt.free(p);
}

section('no allocation per frame');
{
  const e = fixtures.evaluation.find(x => x.affected === 1000 && x.storage === 1);
  const a = rt.loadBaked(readFileSync(join(fixDir, e.asset)), e.asset);
  const clip = rt.loadClip(readFileSync(join(dataDir, 'golden_clip_v1.pnc')), 'golden_clip_v1.pnc');
  const npc = rt.npc(3), params = rt.breathParams('rest');
  a.setRest(floats(e.rest));
  const frame = t => { const o = npc.update(1 / 60, params); const c = clip.sample(t); return [a.weights(c.s, o.v), a.evaluateSparse(c.s, o.v), a.evaluate(o.s, c.v), a.pose(o.s, o.v), o, c]; };
  const first = frame(0);  // first dense call allocates its buffer (once)
  let allocs = 0;
  const realAlloc = rt.m._pnw_alloc;
  rt.m._pnw_alloc = n => (++allocs, realAlloc(n));
  const heap = rt.m.HEAPU8.buffer, size = heap.byteLength;
  let same = true;
  for (let f = 1; f <= 2000; ++f) {
    const r = frame(f / 60);
    for (let i = 0; i < r.length; ++i) same = same && r[i] === first[i];
  }
  rt.m._pnw_alloc = realAlloc;
  check(allocs === 0, `2000 frames allocated ${allocs} wasm blocks`);
  check(same, 'every per-frame call returns the same view / object (no JavaScript allocation of results)');
  check(rt.m.HEAPU8.buffer === heap && heap.byteLength === size, 'wasm memory did not grow');
  console.log(`2000 frames (NPC update, clip sample, weights, sparse, dense, pose): ${allocs} allocations, memory ${size} bytes unchanged`);
  a.free(); clip.free(); npc.free(); params.free();
}

section('clip tools: the native importer and export, compiled to wasm');
{
  for (const c of fixtures.clip_tools) {
    const native = readFileSync(join(fixDir, c.native));
    let out;
    if (c.kind === 'import') {
      out = tools.importRecording(readFileSync(join(fixDir, c.csv)), c.csv, c.rate ? {rate: c.rate} : {});
    } else {
      out = tools.clipFromSamples({rate: c.rate, volume: doubles(c.v), share: doubles(c.s),
                                   events: c.events.map(([time, kind]) => ({time, kind: ['inhale', 'exhale', 'sigh'][kind]})), source: 'samples'});
    }
    const identical = out.bytes.length === native.length && out.bytes.every((x, i) => x === native[i]);
    // Whatever the bytes, both must play the same curve within the fit tolerance.
    const cw = rt.loadClip(out.bytes, 'wasm.pnc'), cn = rt.loadClip(native, c.native);
    let worst = 0;
    for (let t = 0; t <= cn.duration; t += 0.01) worst = Math.max(worst, Math.abs(cw.sample(t, false).v - cn.sample(t, false).v));
    console.log(`${c.kind} ${c.csv || 'samples'}: wasm ${out.bytes.length} bytes, native ${native.length}, identical: ${identical}; ` +
                `curves max |diff| ${worst.toExponential(2)} L`);
    check(identical, `${c.kind} ${c.csv || 'samples'}: the wasm clip tools write the native bytes`);
    cw.free(); cn.free();
  }
  let message = '';
  try { tools.importRecording('time,flow\n0,0.1\n0.01,abc\n', 'rec.csv'); } catch (e) { message = e.message; }
  check(message === "rec.csv:3: column 2 ('flow'): 'abc' is not a number", `importer error message (${message})`);
  try { tools.importRecording('t,v\n0,1\n', 'rec.csv', {rat: 100}); message = ''; } catch (e) { message = e.message; }
  check(message.includes("unknown option or wrong type: 'rat'"), `unknown import option refused (${message})`);
}

console.log(failures ? `FAILED: ${failures} of ${checks} checks` : `wasm runtime tests: ${checks} checks passed`);
process.exit(failures ? 1 : 0);
