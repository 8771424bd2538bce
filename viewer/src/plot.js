// The danger field over time (the paper's Fig. 9) on a canvas: DF, the
// thresholds DF_sup and DF_inf, bands where the task was suspended or
// stopped, and a cursor at the replay's time. Clicking seeks.

const colours = {
  df: '#1f4e9c',
  sup: '#d62728',
  inf: '#2ca02c',
  SUSPENDED: 'rgba(255, 180, 0, 0.22)',
  PROTECTIVE_STOP: 'rgba(214, 39, 40, 0.18)',
  cursor: '#111',
  axis: '#666',
  grid: '#eee',
};

export class DfPlot {
  constructor(canvas, replay, onSeek) {
    this.canvas = canvas;
    this.replay = replay;
    this.t = 0;
    this.margin = { left: 48, right: 12, top: 10, bottom: 26 };
    const df = replay.arrays.df;
    let max = Math.max(replay.df_sup, replay.df_inf);
    for (const v of df) if (Number.isFinite(v) && v > max) max = v;
    this.yMax = max * 1.1;
    this.tMax = replay.duration_s;
    canvas.addEventListener('click', (e) => {
      const r = canvas.getBoundingClientRect();
      onSeek(this.timeAtX(e.clientX - r.left));
    });
    new ResizeObserver(() => this.draw()).observe(canvas);
  }

  xAt(t) {
    const w = this.canvas.clientWidth - this.margin.left - this.margin.right;
    return this.margin.left + (t / this.tMax) * w;
  }
  timeAtX(x) {
    const w = this.canvas.clientWidth - this.margin.left - this.margin.right;
    return Math.min(this.tMax, Math.max(0, ((x - this.margin.left) / w) * this.tMax));
  }
  yAt(v) {
    const h = this.canvas.clientHeight - this.margin.top - this.margin.bottom;
    return this.margin.top + h * (1 - v / this.yMax);
  }
  /** The cursor's x in CSS pixels (for tests and the view). */
  cursorX() {
    return this.xAt(this.t);
  }

  setTime(t) {
    this.t = t;
    this.draw();
  }

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const W = c.clientWidth;
    const H = c.clientHeight;
    if (c.width !== Math.round(W * dpr) || c.height !== Math.round(H * dpr)) {
      c.width = Math.round(W * dpr);
      c.height = Math.round(H * dpr);
    }
    const g = c.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, W, H);
    const { left, right, top, bottom } = this.margin;
    // Bands: suspended and protective stop.
    for (const b of this.replay.bands) {
      g.fillStyle = colours[b.kind] || 'rgba(0,0,0,0.1)';
      const x0 = this.xAt(b.from);
      const x1 = this.xAt(b.to < 0 ? this.tMax : b.to);
      g.fillRect(x0, top, Math.max(1, x1 - x0), H - top - bottom);
    }
    // Axes and grid.
    g.strokeStyle = colours.grid;
    g.fillStyle = colours.axis;
    g.font = '11px system-ui, sans-serif';
    g.lineWidth = 1;
    const yStep = niceStep(this.yMax / 4);
    for (let v = 0; v <= this.yMax; v += yStep) {
      g.beginPath();
      g.moveTo(left, this.yAt(v));
      g.lineTo(W - right, this.yAt(v));
      g.stroke();
      g.fillText(v.toFixed(0), 6, this.yAt(v) + 4);
    }
    const tStep = niceStep(this.tMax / 10);
    for (let t = 0; t <= this.tMax + 1e-9; t += tStep) {
      g.fillText(`${t.toFixed(0)} s`, this.xAt(t) - 8, H - 8);
    }
    g.save();
    g.translate(12, top + (H - top - bottom) / 2);
    g.rotate(-Math.PI / 2);
    g.fillText('DF', 0, 0);
    g.restore();
    // Thresholds.
    g.setLineDash([6, 4]);
    for (const [v, colour, name] of [
      [this.replay.df_sup, colours.sup, 'DF_sup'],
      [this.replay.df_inf, colours.inf, 'DF_inf'],
    ]) {
      g.strokeStyle = colour;
      g.beginPath();
      g.moveTo(left, this.yAt(v));
      g.lineTo(W - right, this.yAt(v));
      g.stroke();
      g.fillStyle = colour;
      g.fillText(name, W - right - 44, this.yAt(v) - 3);
    }
    g.setLineDash([]);
    // DF.
    const times = this.replay.arrays.t;
    const df = this.replay.arrays.df;
    g.strokeStyle = colours.df;
    g.lineWidth = 1.5;
    g.beginPath();
    let pen = false;
    for (let i = 0; i < df.length; ++i) {
      if (!Number.isFinite(df[i])) {
        pen = false;
        continue;
      }
      const x = this.xAt(times[i]);
      const y = this.yAt(df[i]);
      if (pen) g.lineTo(x, y);
      else g.moveTo(x, y);
      pen = true;
    }
    g.stroke();
    // Cursor.
    g.strokeStyle = colours.cursor;
    g.lineWidth = 1;
    const x = this.cursorX();
    g.beginPath();
    g.moveTo(x, top);
    g.lineTo(x, H - bottom);
    g.stroke();
  }
}

function niceStep(raw) {
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}
