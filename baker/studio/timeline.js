// The studio's timeline: a graph editor on a canvas with a time ruler and two lanes, v(t) in
// litres and s(t) (chest share, shown in %), drawn from the trajectory's keyed curves (or, for a
// loaded clip, its sampled curves, read-only). Click a key to select it, drag it (time stays
// between its neighbours), double-click a lane to add a key there, Delete removes the selected
// key; click or drag in the ruler to move the playhead.
const RULER = 22, LEFT = 56, RIGHT = 12, GAP = 10, HIT = 8;
const COLORS = {v: '#2a62c8', s: '#c8482a', grid: '#d8dbe2', text: '#444', head: '#e0245e', clip: '#8a8f99'};

export class Timeline {
  // vRange: the asset's v range (keys stay inside it); the v lane shows the trajectory's own range
  // with room around it, re-framed whenever a model is set (not while a key is dragged).
  constructor(canvas, {vRange, onEditStart, onChange, onEditEnd, onScrub}) {
    this.canvas = canvas;
    this.ctx = canvas.getContext('2d');
    this.vRange = vRange;
    this.on = {editStart: onEditStart, change: onChange, editEnd: onEditEnd, scrub: onScrub};
    this.view = vRange.slice();
    this.model = null;
    this.time = 0;
    this.selected = null;  // {lane: 'v' | 's', index}
    this.drag = null;
    canvas.addEventListener('pointerdown', e => this._down(e));
    canvas.addEventListener('pointermove', e => this._move(e));
    canvas.addEventListener('pointerup', e => this._up(e));
    canvas.addEventListener('dblclick', e => this._double(e));
    new ResizeObserver(() => this.draw()).observe(canvas);
  }
  // model: {curves: {v: Curve, s: Curve}, duration, editable, clip: {v, s, rate} sampled curves or null}
  setModel(model) {
    this.model = model;
    let lo = Infinity, hi = -Infinity;
    if (model.clip) for (const x of model.clip.v) { lo = Math.min(lo, x); hi = Math.max(hi, x); }
    else for (const k of model.curves.v.keys) { lo = Math.min(lo, k.value); hi = Math.max(hi, k.value); }
    if (!(hi >= lo)) lo = hi = 0;
    const m = Math.max(0.25, 0.5 * (hi - lo));
    this.view = [Math.max(this.vRange[0], Math.min(lo, 0) - m), Math.min(this.vRange[1], Math.max(hi, 0) + m)];
    this.draw();
  }
  setTime(t) { this.time = t; this.draw(); }

  // Geometry (CSS pixels).
  _lanes() {
    const h = this.canvas.clientHeight, body = h - RULER - 2 * GAP;
    const vh = Math.round(body * 0.58);
    return {v: {top: RULER + GAP, height: vh, lo: this.view[0], hi: this.view[1], scale: 1, unit: 'L'},
            s: {top: RULER + 2 * GAP + vh, height: body - vh, lo: 0, hi: 1, scale: 100, unit: '%'}};
  }
  _x(t) { return LEFT + (t / this.model.duration) * (this.canvas.clientWidth - LEFT - RIGHT); }
  _t(x) { return Math.min(this.model.duration, Math.max(0, (x - LEFT) / (this.canvas.clientWidth - LEFT - RIGHT) * this.model.duration)); }
  _y(lane, value) { return lane.top + lane.height * (1 - (value - lane.lo) / (lane.hi - lane.lo)); }
  _value(lane, y) { return Math.min(lane.hi, Math.max(lane.lo, lane.lo + (1 - (y - lane.top) / lane.height) * (lane.hi - lane.lo))); }
  _laneAt(y) {
    const l = this._lanes();
    for (const name of ['v', 's']) if (y >= l[name].top - 4 && y <= l[name].top + l[name].height + 4) return name;
    return null;
  }
  _local(e) { const r = this.canvas.getBoundingClientRect(); return {x: e.clientX - r.left, y: e.clientY - r.top}; }
  // A key's position in page (client) coordinates, for tests and tooltips.
  keyPosition(lane, index) {
    const k = this.model.curves[lane].keys[index], r = this.canvas.getBoundingClientRect();
    return {x: r.left + this._x(k.t), y: r.top + this._y(this._lanes()[lane], k.value)};
  }
  _hit(p) {
    if (!this.model || !this.model.editable) return null;
    const lanes = this._lanes();
    let best = null, bestD = HIT;
    for (const name of ['v', 's'])
      this.model.curves[name].keys.forEach((k, index) => {
        const d = Math.hypot(this._x(k.t) - p.x, this._y(lanes[name], k.value) - p.y);
        if (d <= bestD) { bestD = d; best = {lane: name, index}; }
      });
    return best;
  }

  _down(e) {
    if (!this.model) return;
    const p = this._local(e);
    this.canvas.setPointerCapture(e.pointerId);
    const key = this._hit(p);
    if (key) {
      this.selected = key;
      this.drag = {kind: 'key', started: false, start: p};
    } else if (p.y < RULER) {
      this.drag = {kind: 'scrub'};
      this.on.scrub(this._t(p.x));
    } else {
      this.selected = null;
    }
    this.draw();
  }
  _move(e) {
    if (!this.drag) return;
    const p = this._local(e);
    if (this.drag.kind === 'scrub') return this.on.scrub(this._t(p.x));
    if (!this.drag.started) {
      if (Math.hypot(p.x - this.drag.start.x, p.y - this.drag.start.y) < 2) return;
      this.drag.started = true;
      this.on.editStart('move key');
    }
    const {lane, index} = this.selected, l = this._lanes()[lane];
    this.model.curves[lane].move(index, this._t(p.x), this._value(l, p.y));
    this.on.change();
    this.draw();
  }
  _up(e) {
    const edited = this.drag && this.drag.kind === 'key' && this.drag.started;
    this.drag = null;
    if (edited && this.on.editEnd) this.on.editEnd();
    if (this.canvas.hasPointerCapture(e.pointerId)) this.canvas.releasePointerCapture(e.pointerId);
  }
  _double(e) {
    if (!this.model || !this.model.editable) return;
    const p = this._local(e), lane = this._laneAt(p.y);
    if (!lane || p.x < LEFT || this._hit(p)) return;
    this.on.editStart('add key');
    const index = this.model.curves[lane].insert(this._t(p.x), this._value(this._lanes()[lane], p.y));
    this.selected = {lane, index};
    this.on.change();
    this.draw();
  }
  // Deletes the selected key (a lane keeps at least one key). Returns whether one was deleted.
  deleteSelected() {
    if (!this.selected || !this.model.editable) return false;
    const c = this.model.curves[this.selected.lane];
    if (c.keys.length <= 1) return false;
    this.on.editStart('delete key');
    c.remove(this.selected.index);
    this.selected = null;
    this.on.change();
    this.draw();
    return true;
  }

  draw() {
    const c = this.canvas, g = this.ctx, dpr = window.devicePixelRatio || 1;
    const w = c.clientWidth, h = c.clientHeight;
    if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) { c.width = Math.round(w * dpr); c.height = Math.round(h * dpr); }
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    if (!this.model) return;
    const lanes = this._lanes(), d = this.model.duration;
    g.font = '11px sans-serif';
    g.fillStyle = '#f4f5f8';
    g.fillRect(0, 0, w, RULER);
    // Ruler: a tick every 1, 2, 5 or 10 s, whichever gives at least 40 px.
    const step = [0.5, 1, 2, 5, 10, 20, 60].find(s => this._x(s) - this._x(0) >= 40) || 60;
    g.strokeStyle = COLORS.grid;
    g.fillStyle = COLORS.text;
    g.textAlign = 'center';
    for (let t = 0; t <= d + 1e-6; t += step) {
      const x = this._x(t);
      g.beginPath(); g.moveTo(x, RULER - 6); g.lineTo(x, h); g.stroke();
      g.fillText(`${+t.toFixed(1)} s`, x, 12);
    }
    for (const name of ['v', 's']) {
      const l = lanes[name];
      g.strokeStyle = COLORS.grid;
      g.strokeRect(LEFT, l.top, w - LEFT - RIGHT, l.height);
      g.textAlign = 'right';
      g.fillStyle = COLORS[name];
      g.fillText(name === 'v' ? 'v (L)' : 's (%)', LEFT - 6, l.top + l.height / 2 + 4);
      g.fillStyle = COLORS.text;
      g.fillText(`${+(l.hi * l.scale).toFixed(2)}`, LEFT - 6, l.top + 9);
      g.fillText(`${+(l.lo * l.scale).toFixed(2)}`, LEFT - 6, l.top + l.height);
      if (name === 'v' && l.lo < 0 && l.hi > 0) {  // v = 0: the rest (mean) shape
        g.setLineDash([3, 3]);
        g.beginPath(); g.moveTo(LEFT, this._y(l, 0)); g.lineTo(w - RIGHT, this._y(l, 0)); g.stroke();
        g.setLineDash([]);
      }
      g.save();
      g.beginPath(); g.rect(LEFT, l.top - 6, w - LEFT - RIGHT, l.height + 12); g.clip();
      g.lineWidth = 2;
      g.strokeStyle = this.model.editable ? COLORS[name] : COLORS.clip;
      g.beginPath();
      const clip = this.model.clip;
      for (let x = LEFT; x <= w - RIGHT; ++x) {
        const t = this._t(x);
        const value = clip ? clip[name][Math.min(clip[name].length - 1, Math.round(t * clip.rate))] : this.model.curves[name].evaluate(t);
        const y = this._y(l, value);
        if (x === LEFT) g.moveTo(x, y); else g.lineTo(x, y);
      }
      g.stroke();
      if (this.model.editable)
        this.model.curves[name].keys.forEach((k, i) => {
          const x = this._x(k.t), y = this._y(l, k.value), sel = this.selected && this.selected.lane === name && this.selected.index === i;
          g.fillStyle = sel ? '#ffcc00' : '#fff';
          g.strokeStyle = COLORS[name];
          g.lineWidth = 1.5;
          g.beginPath(); g.moveTo(x, y - 6); g.lineTo(x + 6, y); g.lineTo(x, y + 6); g.lineTo(x - 6, y); g.closePath();
          g.fill(); g.stroke();
        });
      g.restore();
    }
    const x = this._x(Math.min(this.time, d));
    g.strokeStyle = COLORS.head;
    g.lineWidth = 1.5;
    g.beginPath(); g.moveTo(x, 0); g.lineTo(x, h); g.stroke();
  }
}
