// The studio's breathing trajectory: keyed curves v(t) (litres, relative to the rest mean shape)
// and s(t) (chest share), the paper's sinusoid generator (section 7.1: amplitude, rate and an
// inhale:exhale ratio) that keys v(t), the breath events a keyed curve implies, and undo. Plain
// JavaScript, no DOM: tests/studio_browser_check.mjs and the page share it.

// A keyed curve. Between keys: monotone cubic Hermite interpolation (Fritsch and Carlson, "Monotone
// piecewise cubic interpolation", SIAM J. Numer. Anal. 17(2), 1980), so a curve never overshoots
// its keys and is flat at every key that is a local extremum, as a graph editor's "auto" tangents
// do. Before the first key and after the last the curve holds their values; the end keys have
// flat tangents.
export class Curve {
  constructor(keys = [], fallback = 0) {
    this.fallback = fallback;
    this.setKeys(keys);
  }
  setKeys(keys) {
    this.keys = keys.map(k => ({t: k.t, value: k.value})).sort((a, b) => a.t - b.t);
    this._tangents();
  }
  toJSON() { return this.keys.map(k => ({t: k.t, value: k.value})); }
  // Interior tangents: the weighted harmonic mean of the neighbouring slopes where they agree in
  // sign, zero at extrema (Fritsch and Butland, SIAM J. Sci. Stat. Comput. 5(2), 1984), which
  // meets the Fritsch-Carlson monotonicity condition.
  _tangents() {
    const k = this.keys, n = k.length;
    this.m = new Float64Array(n);
    if (n < 2) return;
    const h = [], d = [];
    for (let i = 0; i + 1 < n; ++i) {
      h.push(Math.max(1e-9, k[i + 1].t - k[i].t));
      d.push((k[i + 1].value - k[i].value) / h[i]);
    }
    for (let i = 1; i + 1 < n; ++i) {
      if (d[i - 1] * d[i] <= 0) continue;
      const w1 = 2 * h[i] + h[i - 1], w2 = h[i] + 2 * h[i - 1];
      this.m[i] = (w1 + w2) / (w1 / d[i - 1] + w2 / d[i]);
    }
    // Ends: flat, so a breath that starts and ends at its trough loops without a kink.
    this.m[0] = 0;
    this.m[n - 1] = 0;
  }
  evaluate(t) {
    const k = this.keys, n = k.length;
    if (n === 0) return this.fallback;
    if (t <= k[0].t) return k[0].value;
    if (t >= k[n - 1].t) return k[n - 1].value;
    let lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (k[mid].t <= t) lo = mid; else hi = mid;
    }
    const a = k[lo], b = k[hi], h = b.t - a.t, f = (t - a.t) / h;
    const f2 = f * f, f3 = f2 * f;
    return (2 * f3 - 3 * f2 + 1) * a.value + (f3 - 2 * f2 + f) * h * this.m[lo] +
           (-2 * f3 + 3 * f2) * b.value + (f3 - f2) * h * this.m[hi];
  }
  // Index of the inserted key (a key at the same time, within 1 ms, is replaced).
  insert(t, value) {
    const same = this.keys.findIndex(k => Math.abs(k.t - t) < 1e-3);
    if (same >= 0) this.keys[same].value = value;
    else this.keys.push({t, value});
    this.setKeys(this.keys);
    return this.keys.findIndex(k => Math.abs(k.t - t) < 1e-3);
  }
  remove(index) {
    this.keys.splice(index, 1);
    this.setKeys(this.keys);
  }
  // Moves key i to (t, value), keeping it strictly between its neighbours (a key never passes
  // another, as in a graph editor).
  move(i, t, value) {
    const k = this.keys, gap = 0.02;
    const lo = i > 0 ? k[i - 1].t + gap : 0, hi = i + 1 < k.length ? k[i + 1].t - gap : Infinity;
    k[i].t = Math.min(Math.max(t, lo), hi);
    k[i].value = value;
    this._tangents();
  }
}

// The paper's sinusoidal breathing (section 7.1) as v keys: whole breaths of period 60 / rate s,
// each rising from -amplitude to +amplitude in the inhale share ratio / (1 + ratio) of the breath
// (ratio = inhale : exhale duration), then falling back. `seconds` is rounded to whole breaths
// (at least one) so the curve loops; returns {keys, duration}.
export function sinusoidKeys({amplitude, rateBpm, inhaleRatio, seconds}) {
  const period = 60 / rateBpm, inhale = period * inhaleRatio / (1 + inhaleRatio);
  const breaths = Math.max(1, Math.round(seconds / period));
  const keys = [];
  for (let b = 0; b < breaths; ++b) {
    keys.push({t: b * period, value: -amplitude});
    keys.push({t: b * period + inhale, value: amplitude});
  }
  keys.push({t: breaths * period, value: -amplitude});
  return {keys, duration: breaths * period};
}

// Breath events of a keyed v(t): a key below (or level with) both neighbours is an inhale onset, one
// above both an exhale onset; the monotone interpolation puts the curve's extrema exactly there.
// The last key is left out when it repeats the first at the loop point (an event at t = duration
// is the next loop's first).
export function keyEvents(curve, duration) {
  const k = curve.keys, out = [];
  for (let i = 0; i < k.length; ++i) {
    if (k[i].t >= duration - 1e-6 && i > 0) continue;
    const prev = i > 0 ? k[i - 1].value : null, next = i + 1 < k.length ? k[i + 1].value : null;
    const low = (prev === null || k[i].value <= prev) && (next === null || k[i].value <= next);
    const high = (prev === null || k[i].value >= prev) && (next === null || k[i].value >= next);
    if (low && !high) out.push({time: k[i].t, kind: 'inhale'});
    else if (high && !low) out.push({time: k[i].t, kind: 'exhale'});
  }
  return out;
}

// Uniform samples t_k = k / rate over [0, duration] of a source function t -> [v, s].
export function sampleTrajectory(at, duration, rate) {
  const n = Math.max(2, Math.round(duration * rate) + 1);
  const volume = new Float64Array(n), share = new Float64Array(n);
  for (let i = 0; i < n; ++i) {
    const [v, s] = at(Math.min(duration, i / rate));
    volume[i] = v;
    share[i] = s;
  }
  return {rate, duration: (n - 1) / rate, volume, share};
}

// Undo and redo over snapshots of the editable state (JSON text). push() before each edit.
export class History {
  constructor(limit = 200) { this.limit = limit; this.undoStack = []; this.redoStack = []; }
  push(state) {
    const text = JSON.stringify(state);
    if (this.undoStack[this.undoStack.length - 1] === text) return;
    this.undoStack.push(text);
    if (this.undoStack.length > this.limit) this.undoStack.shift();
    this.redoStack.length = 0;
  }
  undo(current) {
    if (!this.undoStack.length) return null;
    this.redoStack.push(JSON.stringify(current));
    return JSON.parse(this.undoStack.pop());
  }
  redo(current) {
    if (!this.redoStack.length) return null;
    this.undoStack.push(JSON.stringify(current));
    return JSON.parse(this.redoStack.pop());
  }
}
