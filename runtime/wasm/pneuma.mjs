// Pneuma's runtime in WebAssembly: an ES module over the raw C exports of pneuma_runtime.wasm
// (include/pneuma/pneuma.h and clip.h). The same C code as the native runtime, the same rules:
//   - an asset (.pnb) or clip (.pnc) is placed once in wasm memory at load time (the only copy)
//     and used in place, exactly like pn_baked_load on the caller's bytes;
//   - every per-frame call (weights, evaluate, pose, clip sample, NPC update) writes into buffers
//     allocated once at load time and returns a typed-array view of them: no allocation per frame,
//     in C or in JavaScript (the views are rebuilt only when wasm memory grew, i.e. after a load).
// Views returned by per-frame calls are overwritten by the next call: copy what you keep.
//
//   import {loadRuntime} from './pneuma.mjs';
//   const rt = await loadRuntime();                        // fetches pneuma_runtime.wasm beside this file
//   const hero = rt.loadBaked(await (await fetch('hero.pnb')).arrayBuffer(), 'hero.pnb');
//   const deltas = hero.evaluateSparse(s, v);              // Float32Array, affectedCount x 3 (metres)
//   const idx = hero.affectedIndices;                      // which vertex each delta belongs to
//
// Node: pass the bytes, loadRuntime({wasmBinary: fs.readFileSync('pneuma_runtime.wasm')}).
import createPneumaRuntime from './pneuma_runtime.js';

// pn_result codes (pneuma.h), by value.
export const RESULT_NAMES = ['PN_OK', 'PN_ERROR_NULL_ARGUMENT', 'PN_ERROR_TRUNCATED', 'PN_ERROR_BAD_MAGIC',
  'PN_ERROR_UNSUPPORTED_VERSION', 'PN_ERROR_BAD_HEADER', 'PN_ERROR_CHECKSUM', 'PN_ERROR_BAD_SECTION',
  'PN_ERROR_MISSING_SECTION', 'PN_ERROR_SIZE_MISMATCH', 'PN_ERROR_INDEX_OUT_OF_RANGE', 'PN_ERROR_BAD_VALUE',
  'PN_ERROR_MISALIGNED', 'PN_ERROR_BUFFER_TOO_SMALL', 'PN_ERROR_INVALID_ARGUMENT', 'PN_ERROR_NOT_LINEAR'];
export const ISA = {scalar: 0, sse2: 1, avx2: 2, neon: 3, avx512: 4, wasm_simd128: 5, auto: 255};
export const BREATH_STATES = ['sinusoid', 'rest', 'deep', 'exertion', 'panting', 'speech'];
export const EVENT_NAMES = ['inhale', 'exhale', 'sigh'];

// pn_breath_params fields in declaration order (clip.h); each is 4 bytes in wasm32, which the
// node test checks against sizeof (pnw_sizeof(3)). Names as in C.
export const BREATH_PARAM_FIELDS = ['state', 'expiration', 'amplitude_l', 'frequency_hz', 'rate_bpm', 'tidal_volume_l',
  'inspiration_fraction', 'pause_fraction', 'expiration_decay', 'variability', 'sigh_interval_s', 'sigh_factor',
  'chest_share', 'effort', 'effort_rise_s', 'effort_recovery_s', 'max_rate_bpm', 'max_tidal_volume_l',
  'max_inspiration_fraction', 'exertion_eelv_l', 'exertion_chest_share', 'phrases', 'phrase_count',
  'speech_end_level_l', 'rest_level_l'];
const PARAM_INTS = new Set(['state', 'expiration', 'phrases', 'phrase_count']);
// pn_clip_info (64 bytes, docs/format.md): name and type of each 4-byte field.
const CLIP_INFO_FIELDS = [['duration_s', 'f'], ['flags', 'u'], ['event_count', 'u'], ['v_zero', 'u'],
  ['rest_level_l', 'f'], ['source_rate_hz', 'f'], ['breath_rate_bpm', 'f'], ['tidal_volume_l', 'f'],
  ['tolerance_l', 'f'], ['max_error_l', 'f'], ['share_tolerance', 'f'], ['share_max_error', 'f'], ['default_share', 'f']];
// pn_baked_info (64 bytes).
const BAKED_INFO_FIELDS = [['vertex_count', 'u'], ['affected_count', 'u'], ['padded_count', 'u'], ['run_count', 'u'],
  ['basis_count', 'u'], ['storage', 'u'], ['has_normals', 'u'], ['joint_count', 'u'], ['max_error_m', 'f'],
  ['rest_volume_l', 'f']];
const SIZEOF = {baked: 0, clip: 1, cursor: 2, params: 3, npc: 4, output: 5, event: 6, clipInfo: 7, evalJob: 8};

export class PneumaError extends Error {
  constructor(what, code, message) {
    super(`${what}: ${message} (${RESULT_NAMES[code] || code})`);
    this.code = code;
    this.codeName = RESULT_NAMES[code] || String(code);
  }
}

// Loads the module. options.wasmBinary: the .wasm bytes (node, or a page that has them);
// otherwise options.wasmUrl (default: pneuma_runtime.wasm beside this module) is fetched.
export async function loadRuntime(options = {}) {
  let binary = options.wasmBinary;
  if (!binary) {
    const url = options.wasmUrl || new URL('./pneuma_runtime.wasm', import.meta.url);
    const response = await fetch(url);
    if (!response.ok) throw new Error(`pneuma: cannot fetch ${url}: HTTP ${response.status}`);
    binary = await response.arrayBuffer();
  }
  return new Runtime(await createPneumaRuntime({wasmBinary: binary}));
}

function bytesOf(data) {
  if (data instanceof Uint8Array) return data;
  if (data instanceof ArrayBuffer) return new Uint8Array(data);
  if (ArrayBuffer.isView(data)) return new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  throw new TypeError('pneuma: expected an ArrayBuffer or a typed array');
}

export class Runtime {
  constructor(module) {
    this.m = module;
    this._decoder = new TextDecoder();
  }
  // Memory helpers (load time only).
  alloc(bytes) {
    const p = this.m._pnw_alloc(bytes);
    if (!p && bytes) throw new Error(`pneuma: out of wasm memory (${bytes} bytes)`);
    return p;
  }
  free(p) { if (p) this.m._pnw_free(p); }
  sizeof(what) { return this.m._pnw_sizeof(SIZEOF[what]); }
  cString(ptr, length) {
    if (!ptr) return null;
    const h = this.m.HEAPU8;
    let end = ptr;
    if (length === undefined) while (h[end]) ++end;
    else end = ptr + length;
    return this._decoder.decode(h.subarray(ptr, end));
  }
  message(code) { return this.cString(this.m._pn_result_message(code)); }
  check(what, code) { if (code !== 0) throw new PneumaError(what, code, this.message(code)); }
  // Places bytes in wasm memory, 16-byte aligned (the loaders' requirement). Returns the pointer.
  place(data) {
    const b = bytesOf(data);
    const p = this.alloc(b.length);
    this.m.HEAPU8.set(b, p);
    return p;
  }
  readStruct(ptr, fields) {
    const out = {};
    const u = this.m.HEAPU32, f = this.m.HEAPF32;
    fields.forEach(([name, type], i) => { out[name] = type === 'f' ? f[(ptr >> 2) + i] : u[(ptr >> 2) + i]; });
    return out;
  }

  // Kernel sets: 'scalar', 'wasm_simd128' (when this build has it), 'auto'.
  get isa() { return this.cString(this.m._pn_isa_name(this.m._pn_active_isa())); }
  isaSupported(name) { return !!this.m._pn_isa_supported(ISA[name] ?? -1); }
  setIsa(name) { this.check(`setIsa(${name})`, this.m._pn_set_isa(ISA[name] ?? 77)); }
  crc32(data) {
    const p = this.place(data);
    try { return this.m._pn_crc32(0, p, bytesOf(data).length) >>> 0; } finally { this.free(p); }
  }

  // A baked asset (.pnb). `name` labels errors. Throws PneumaError for a bad asset.
  loadBaked(data, name = 'asset') { return new Baked(this, data, name); }
  // A breath clip (.pnc).
  loadClip(data, name = 'clip') { return new Clip(this, data, name); }
  // Procedural generator parameters, preset for a state ('rest', 'sinusoid', ...).
  breathParams(state = 'rest') { return new BreathParams(this, state); }
  // One NPC's playback state (clip or procedural), pn_breath_npc.
  npc(seed = 1) { return new BreathNpc(this, seed); }
}

// A view that is rebuilt only when wasm memory grew (its buffer changed).
class HeapView {
  constructor(rt, Type, ptr, length) { Object.assign(this, {rt, Type, ptr, length, view: null}); }
  get() {
    const heap = this.rt.m.HEAPU8.buffer;
    if (!this.view || this.view.buffer !== heap) this.view = new this.Type(heap, this.ptr, this.length);
    return this.view;
  }
}

// Places an asset's bytes in wasm memory once (its only copy) and loads them into a new handle
// of kind ('baked' | 'clip') stored at owner[field], with the C loader load(bytes, size,
// handle). A refusal frees what was taken (owner.free()) and throws rt.check's error.
function placeAndLoad(owner, rt, data, name, kind, field, load) {
  Object.assign(owner, {rt, name, size: bytesOf(data).length});
  owner._bytes = rt.place(data);
  owner[field] = rt.alloc(rt.sizeof(kind));
  const r = load(owner._bytes, owner.size, owner[field]);
  if (r !== 0) {
    owner.free();
    rt.check(name, r);
  }
}

export class Baked {
  constructor(rt, data, name) {
    const m = rt.m;
    placeAndLoad(this, rt, data, name, 'baked', '_baked', m._pn_baked_load);
    this.info = rt.readStruct(m._pnw_baked_info(this._baked), BAKED_INFO_FIELDS);
    this.vertexCount = this.info.vertex_count;
    this.affectedCount = this.info.affected_count;
    this.basisCount = this.info.basis_count;
    this.jointCount = this.info.joint_count;
    this.hasNormals = !!this.info.has_normals;
    // Ranges of s and v (pn_baked_ranges).
    const r4 = rt.alloc(16);
    m._pn_baked_ranges(this._baked, r4, r4 + 4, r4 + 8, r4 + 12);
    const [sMin, sMax, vMin, vMax] = m.HEAPF32.subarray(r4 >> 2, (r4 >> 2) + 4);
    rt.free(r4);
    this.ranges = {sMin, sMax, vMin, vMax};
    const sz = rt.alloc(8);
    const meta = m._pn_baked_metadata(this._baked, sz);
    const metaText = rt.cString(meta, m.HEAPU32[sz >> 2]);
    rt.free(sz);
    try { this.metadata = metaText ? JSON.parse(metaText) : {}; } catch { this.metadata = {}; }
    this.jointNames = [];
    for (let j = 0; j < this.jointCount; ++j) this.jointNames.push(rt.cString(m._pn_baked_joint_name(this._baked, j)));
    // Output buffers, allocated once: weights, sparse deltas, dense vertices, pose quaternions.
    const M = Math.max(1, this.basisCount), A = this.affectedCount, N = this.vertexCount;
    this._w = rt.alloc(4 * M);
    this._sparse = rt.alloc(12 * Math.max(1, A));
    this._normals = rt.alloc(12 * Math.max(1, A));
    this._dense = 0;  // on first dense call (N x 3 floats)
    this._rest = 0;
    this._pose = rt.alloc(16 * Math.max(1, this.jointCount));
    this._views = {
      w: new HeapView(rt, Float32Array, this._w, this.basisCount),
      sparse: new HeapView(rt, Float32Array, this._sparse, 3 * A),
      normals: new HeapView(rt, Float32Array, this._normals, 3 * A),
      pose: new HeapView(rt, Float32Array, this._pose, 4 * this.jointCount),
    };
    const idx = rt.alloc(4 * Math.max(1, A));
    m._pn_baked_affected_indices(this._baked, idx, A);
    this.affectedIndices = new Uint32Array(m.HEAPU32.buffer, idx, A).slice();
    rt.free(idx);
  }
  get pointer() { return this._baked; }
  lodErrorMm(k) { return this.rt.m._pn_baked_lod_error_mm(this._baked, k); }
  lodForError(mm) { return this.rt.m._pn_baked_lod_for_error(this._baked, mm); }
  findJoint(name) {
    const p = this.rt.place(new TextEncoder().encode(name + '\0'));
    try { return this.rt.m._pn_baked_find_joint(this._baked, p); } finally { this.rt.free(p); }
  }
  // w_m(s, v) for all bases (s and v clamped to the table's ranges). Float32Array view.
  weights(s, v) {
    this.rt.check(`${this.name}: pn_weights`, this.rt.m._pn_weights(this._baked, s, v, this._w, this.basisCount));
    return this._views.w.get();
  }
  // Sparse deltas (metres, the asset's normalised frame: Y up, +Z forward) of the affected
  // vertices (affectedIndices), first k bases. options.normals: the normal deltas instead.
  evaluateSparse(s, v, k = this.basisCount, normals = false) {
    this.weights(s, v);
    const out = normals ? this._normals : this._sparse;
    this.rt.check(`${this.name}: pn_evaluate_sparse`, this.rt.m._pn_evaluate_sparse(
      this._baked, this._w, k, normals ? 1 : 0, out, 12, this.affectedCount));
    return (normals ? this._views.normals : this._views.sparse).get();
  }
  // Rest positions for evaluate() (vertexCount x 3 floats), copied into wasm memory once.
  setRest(positions) {
    if (positions.length !== 3 * this.vertexCount)
      throw new RangeError(`${this.name}: setRest needs ${3 * this.vertexCount} floats, got ${positions.length}`);
    if (!this._rest) this._rest = this.rt.alloc(12 * this.vertexCount);
    this.rt.m.HEAPF32.set(positions, this._rest >> 2);
  }
  clearRest() { this.rt.free(this._rest); this._rest = 0; }
  // Dense: every vertex, rest + delta when setRest was called, else delta. Float32Array view.
  evaluate(s, v, k = this.basisCount, normals = false) {
    const m = this.rt.m;
    if (!this._dense) {
      this._dense = this.rt.alloc(12 * Math.max(1, this.vertexCount));
      this._views.dense = new HeapView(this.rt, Float32Array, this._dense, 3 * this.vertexCount);
      this._job = this.rt.alloc(this.rt.sizeof('evalJob'));
    }
    this.weights(s, v);
    // pn_eval_job in wasm32: 9 four-byte fields (pointers and size_t are 32-bit).
    const j = this._job >> 2, u = m.HEAPU32;
    u[j] = this._baked; u[j + 1] = this._w; u[j + 2] = k; u[j + 3] = normals ? 1 : 0;
    u[j + 4] = this._rest; u[j + 5] = this._rest ? 12 : 0; u[j + 6] = this._dense; u[j + 7] = 12; u[j + 8] = this.vertexCount;
    this.rt.check(`${this.name}: pn_evaluate`, m._pn_evaluate(this._job));
    return this._views.dense.get();
  }
  // Breathing pose: per-joint rotation deltas (x, y, z, w) for jointNames. Float32Array view.
  pose(s, v, gender = 0.5, intensity = 1) {
    this.rt.check(`${this.name}: pn_pose`, this.rt.m._pn_pose(this._baked, s, v, gender, intensity, this._pose, this.jointCount));
    return this._views.pose.get();
  }
  free() {
    for (const p of ['_w', '_sparse', '_normals', '_dense', '_rest', '_pose', '_job', '_baked', '_bytes']) {
      this.rt.free(this[p]);
      this[p] = 0;
    }
  }
}

export class Clip {
  constructor(rt, data, name) {
    const m = rt.m;
    placeAndLoad(this, rt, data, name, 'clip', '_clip', m._pn_clip_load);
    this.info = rt.readStruct(m._pnw_clip_info(this._clip), CLIP_INFO_FIELDS);
    this.duration = this.info.duration_s;
    this.loopable = !!(this.info.flags & 1);
    this.hasShare = !!(this.info.flags & 2);
    this.events = [];
    const ev = m._pn_clip_events(this._clip);
    for (let e = 0; e < m._pn_clip_event_count(this._clip); ++e)
      this.events.push({time: m.HEAPF32[(ev >> 2) + 2 * e], kind: EVENT_NAMES[m.HEAPU32[(ev >> 2) + 2 * e + 1]]});
    const sz = rt.alloc(8);
    const metaText = rt.cString(m._pn_clip_metadata(this._clip, sz), m.HEAPU32[sz >> 2]);
    rt.free(sz);
    try { this.metadata = metaText ? JSON.parse(metaText) : {}; } catch { this.metadata = {}; }
    this._cursor = rt.alloc(rt.sizeof('cursor'));
    m._pn_clip_cursor_reset(this._cursor);
    this._vs = rt.alloc(8);
    this._sample = {v: 0, s: 0, rest: 0};  // reused by sample()
  }
  get pointer() { return this._clip; }
  // The clip at time t (wrapped with loop, else clamped): {v, s, rest} where v is the stored
  // volume minus rest_level_l (the rest-relative v of pn_weights), s the chest share. The
  // returned object is reused by the next call.
  sample(t, loop = true) {
    const m = this.rt.m;
    m._pn_clip_sample(this._clip, t, loop ? 1 : 0, this._cursor, this._vs, this._vs + 4);
    const o = this._sample;
    o.rest = this.info.rest_level_l;
    o.v = m.HEAPF32[this._vs >> 2] - o.rest;
    o.s = m.HEAPF32[(this._vs >> 2) + 1];
    return o;
  }
  wrapTime(t, loop = true) { return this.rt.m._pn_clip_wrap_time(this._clip, t, loop ? 1 : 0); }
  free() {
    for (const p of ['_cursor', '_vs', '_clip', '_bytes']) {
      this.rt.free(this[p]);
      this[p] = 0;
    }
  }
}

// pn_breath_params in wasm memory; set(fields) writes named fields (C names).
export class BreathParams {
  constructor(rt, state) {
    this.rt = rt;
    this._p = rt.alloc(rt.sizeof('params'));
    const index = BREATH_STATES.indexOf(state);
    rt.check(`breathParams(${state})`, rt.m._pn_breath_params_preset(index < 0 ? 99 : index, this._p));
  }
  get pointer() { return this._p; }
  get(name) {
    const i = BREATH_PARAM_FIELDS.indexOf(name);
    if (i < 0) throw new RangeError(`pneuma: no breath parameter '${name}'`);
    return PARAM_INTS.has(name) ? this.rt.m.HEAPU32[(this._p >> 2) + i] : this.rt.m.HEAPF32[(this._p >> 2) + i];
  }
  set(fields) {
    for (const [name, value] of Object.entries(fields)) {
      const i = BREATH_PARAM_FIELDS.indexOf(name);
      if (i < 0 || name === 'phrases') throw new RangeError(`pneuma: cannot set breath parameter '${name}'`);
      if (PARAM_INTS.has(name)) this.rt.m.HEAPU32[(this._p >> 2) + i] = value;
      else this.rt.m.HEAPF32[(this._p >> 2) + i] = value;
    }
    return this;
  }
  restMean() { return this.rt.m._pn_breath_rest_mean(this._p); }
  validate() { this.rt.check('breath parameters', this.rt.m._pn_breath_params_validate(this._p)); return this; }
  free() { this.rt.free(this._p); this._p = 0; }
}

export class BreathNpc {
  constructor(rt, seed) {
    this.rt = rt;
    this._npc = rt.alloc(rt.sizeof('npc'));
    this._out = rt.alloc(rt.sizeof('output'));
    this.maxEvents = 8;
    this._events = rt.alloc(rt.sizeof('event') * this.maxEvents);
    rt.m._pn_breath_npc_init(this._npc, seed >>> 0);
    this._controls = new HeapView(rt, Float32Array, rt.m._pnw_npc_controls(this._npc), 4);
    this._output = {v: 0, s: 0, poseIntensity: 1, eventMask: 0, eventCount: 0, events: new Uint32Array(this.maxEvents)};
  }
  // Controls (pn_breath_npc fields): chest share and its weight over the source's s, pose
  // intensity, volume scale.
  get chestShare() { return this._controls.get()[0]; }
  set chestShare(x) { this._controls.get()[0] = x; }
  get chestShareWeight() { return this._controls.get()[1]; }
  set chestShareWeight(x) { this._controls.get()[1] = x; }
  get poseIntensity() { return this._controls.get()[2]; }
  set poseIntensity(x) { this._controls.get()[2] = x; }
  get volumeScale() { return this._controls.get()[3]; }
  set volumeScale(x) { this._controls.get()[3] = x; }
  playClip(clip, offset = 0, fade = 0, loop = true) {
    this.rt.check('pn_breath_npc_play_clip', this.rt.m._pn_breath_npc_play_clip(this._npc, clip.pointer, offset, fade, loop ? 1 : 0));
  }
  playProcedural(fade = 0) { this.rt.check('pn_breath_npc_play_procedural', this.rt.m._pn_breath_npc_play_procedural(this._npc, fade)); }
  seek(t) { this.rt.m._pn_breath_npc_seek(this._npc, t); }
  // Advances by dt seconds; `params` (BreathParams) drives the procedural source. Returns a
  // reused object {v, s, poseIntensity, eventMask, eventCount, events (kinds, first eventCount)}.
  update(dt, params = null) {
    const m = this.rt.m;
    this.rt.check('pn_breath_npc_update', m._pn_breath_npc_update(this._npc, params ? params.pointer : 0, dt, this._out,
                                                                this._events, this.maxEvents));
    const o = this._output, q = this._out >> 2;
    o.v = m.HEAPF32[q]; o.s = m.HEAPF32[q + 1]; o.poseIntensity = m.HEAPF32[q + 2];
    o.eventMask = m.HEAPU32[q + 3]; o.eventCount = m.HEAPU32[q + 4];
    for (let e = 0; e < Math.min(o.eventCount, this.maxEvents); ++e) o.events[e] = m.HEAPU32[(this._events >> 2) + 2 * e];
    return o;
  }
  free() {
    for (const p of ['_npc', '_out', '_events']) {
      this.rt.free(this[p]);
      this[p] = 0;
    }
  }
}
