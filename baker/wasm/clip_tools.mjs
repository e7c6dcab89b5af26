// The clip tools of pneuma::baker_core in WebAssembly (clip_tools.wasm, baker/wasm/clip_tools.cpp):
// the recording importer of `pneuma-bake clip` and the keyed-trajectory export, each returning
// .pnc bytes. Offline tools (they allocate per call); the runtime that plays the result is
// pneuma.mjs.
//   const tools = await loadClipTools();
//   const {bytes, report} = tools.importRecording(csvText, 'session.csv', {rate: 100});
//   const pnc = tools.clipFromSamples({rate: 100, volume, share, events, loopable: true});
import createClipTools from './clip_tools.js';

export const EVENT_KINDS = {inhale: 0, exhale: 1, sigh: 2};

export async function loadClipTools(options = {}) {
  let binary = options.wasmBinary;
  if (!binary) {
    const url = options.wasmUrl || new URL('./clip_tools.wasm', import.meta.url);
    const response = await fetch(url);
    if (!response.ok) throw new Error(`clip tools: cannot fetch ${url}: HTTP ${response.status}`);
    binary = await response.arrayBuffer();
  }
  return new ClipTools(await createClipTools({wasmBinary: binary}));
}

export class ClipTools {
  constructor(module) {
    this.m = module;
    this._decoder = new TextDecoder();
    this._encoder = new TextEncoder();
  }
  _string(ptr) {
    if (!ptr) return null;
    const h = this.m.HEAPU8;
    let end = ptr;
    while (h[end]) ++end;
    return this._decoder.decode(h.subarray(ptr, end));
  }
  _put(bytes) {
    const p = this.m._pnt_alloc(Math.max(1, bytes.byteLength));
    this.m.HEAPU8.set(bytes, p);
    return p;
  }
  _putString(text) { return this._put(this._encoder.encode(text + '\0')); }
  _putTyped(typed) { return this._put(new Uint8Array(typed.buffer, typed.byteOffset, typed.byteLength)); }
  // Takes a result handle: {bytes (Uint8Array copy of the .pnc), report} or throws with the
  // importer's own message (file, line, what to fix).
  _take(result) {
    try {
      const message = this._string(this.m._pnt_message(result));
      if (message) throw new Error(message);
      const p = this.m._pnt_bytes(result), n = this.m._pnt_size(result);
      return {bytes: this.m.HEAPU8.slice(p, p + n), report: this._string(this.m._pnt_report(result)) || ''};
    } finally {
      this.m._pnt_free(result);
    }
  }

  // A spirometer / belt recording (CSV or TSV text) -> .pnc, exactly as `pneuma-bake clip`:
  // options as its flags: rate (Hz, when there is no time column), signal (flow, volume, belt),
  // time, column, abdomen, tolerance (L), 'share-tolerance'.
  importRecording(text, name = 'recording.csv', options = {}) {
    const bytes = typeof text === 'string' ? this._encoder.encode(text) : new Uint8Array(text);
    const ptrs = [this._put(bytes), this._putString(name), this._putString(JSON.stringify(options))];
    try {
      return this._take(this.m._pnt_import_csv(ptrs[0], bytes.byteLength, ptrs[1], ptrs[2]));
    } finally {
      for (const p of ptrs) this.m._pnt_dealloc(p);
    }
  }

  // A keyed trajectory sampled at `rate` Hz -> .pnc (baker build_clip_from_samples): volume
  // (litres, rest-relative) and optional share arrays of equal length, events [{time, kind}]
  // (kind 'inhale', 'exhale' or 'sigh'), loopable, tolerance (L, default 0.01), shareTolerance.
  clipFromSamples({rate, volume, share = null, events = [], loopable = false, tolerance = 0.01, shareTolerance = 0.01,
                   source = 'studio'}) {
    const n = volume.length;
    const times = new Float32Array(events.map(e => e.time));
    const kinds = new Uint32Array(events.map(e => EVENT_KINDS[e.kind] ?? 99));
    const ptrs = [this._putTyped(Float64Array.from(volume)), share ? this._putTyped(Float64Array.from(share)) : 0,
                  this._putTyped(times), this._putTyped(kinds), this._putString(source)];
    try {
      return this._take(this.m._pnt_clip_from_samples(ptrs[0], ptrs[1], n, rate, ptrs[2], ptrs[3], events.length,
                                                      loopable ? 1 : 0, tolerance, shareTolerance, ptrs[4]));
    } finally {
      for (const p of ptrs) if (p) this.m._pnt_dealloc(p);
    }
  }
}
