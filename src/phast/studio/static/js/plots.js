// Live plots of the task's features: one canvas per panel the task declares (its series,
// the tree's thresholds on the panel's feature as dashed lines, the task's reference lines),
// over the trial's time, the background shaded by the active phase.

import {h} from "./dom.js";

const PAD = {left: 46, right: 8, top: 16, bottom: 18};
const MIN_SPAN_S = 5;
const LABEL_GAP_PX = 13;

/** The time axis's span (s): the run so far with room ahead (at least ``MIN_SPAN_S``), never
 * past the trial's length, so an early run fills the plot rather than a sliver of it. */
export function timeSpan(tNow, duration) {
  const full = Math.max(duration || 0, tNow || 0, 1e-3);
  return Math.min(full, Math.max(MIN_SPAN_S, (tNow || 0) * 1.15));
}

/** Label heights (px, top of the text) that keep ``ys`` at least ``gap`` apart, in order,
 * within [top, bottom]: labels of thresholds close together are stacked, not overlaid. */
export function spreadLabels(ys, top, bottom, gap = LABEL_GAP_PX) {
  const order = ys.map((y, i) => [y, i]).sort((a, b) => a[0] - b[0]);
  const out = new Array(ys.length);
  let last = -Infinity;
  for (const [y, i] of order) {
    const placed = Math.min(bottom, Math.max(top, y, last + gap));
    out[i] = placed;
    last = placed;
  }
  return out;
}

export class Plots {
  constructor(container) {
    this.container = container;
    this.panels = [];
    this.pending = false;
  }

  /** Lay out the panels of a run's ``start`` message. */
  setup(start) {
    this.start = start;
    this.duration = start.duration_s;
    this.index = new Map(start.series.map((s, i) => [s.name, i]));
    this.t = [];
    this.phase = [];
    this.values = [];
    this.panels = start.panels.map((panel) => {
      const canvas = h("canvas", {"aria-label": panel.ylabel});
      this.container.append(h("div", {class: "plot", "data-panel": panel.ylabel}, canvas));
      return {panel, canvas};
    });
    this.container.replaceChildren(...this.panels.map((p) => p.canvas.parentElement));
    this.draw();
  }

  clear() {
    this.container.replaceChildren();
    this.panels = [];
  }

  push(frame) {
    if (!this.panels.length) return;
    this.t.push(frame.t);
    this.phase.push(frame.active);
    this.values.push(frame.sample);
    if (!this.pending) {
      this.pending = true;
      requestAnimationFrame(() => {
        this.pending = false;
        this.draw();
      });
    }
  }

  draw() {
    for (const p of this.panels) this.drawPanel(p);
  }

  drawPanel({panel, canvas}) {
    const ratio = window.devicePixelRatio || 1;
    const w = canvas.clientWidth || 380;
    const hgt = canvas.clientHeight || 130;
    if (canvas.width !== Math.round(w * ratio)) {
      canvas.width = Math.round(w * ratio);
      canvas.height = Math.round(hgt * ratio);
    }
    const g = canvas.getContext("2d");
    g.setTransform(ratio, 0, 0, ratio, 0, 0);
    g.clearRect(0, 0, w, hgt);
    const x0 = PAD.left;
    const x1 = w - PAD.right;
    const y0 = PAD.top;
    const y1 = hgt - PAD.bottom;
    const thresholds = (this.start.thresholds[panel.feature] || []);
    const lines = panel.lines.filter((ln) => this.index.has(ln.series));
    let lo = Infinity;
    let hi = -Infinity;
    for (const v of this.values) {
      for (const ln of lines) {
        const y = v[this.index.get(ln.series)];
        if (y === null) continue;
        lo = Math.min(lo, y * ln.scale);
        hi = Math.max(hi, y * ln.scale);
      }
    }
    for (const [v] of thresholds) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    for (const r of panel.references) { lo = Math.min(lo, r.value); hi = Math.max(hi, r.value); }
    if (!Number.isFinite(lo)) { lo = 0; hi = 1; }
    if (hi - lo < 1e-9) { hi = lo + 1; }
    const margin = (hi - lo) * 0.08;
    lo -= margin;
    hi += margin;
    const T = timeSpan(this.t.at(-1) || 0, this.duration);
    const X = (t) => x0 + ((x1 - x0) * t) / T;
    const Y = (v) => y1 - ((y1 - y0) * (v - lo)) / (hi - lo);
    // phase bands
    const colours = this.start.phase_colours;
    for (let i = 1; i < this.t.length; i++) {
      const k = this.phase[i];
      g.fillStyle = k >= 0 ? colours[k] : this.start.no_phase_colour;
      g.globalAlpha = 0.16;
      g.fillRect(X(this.t[i - 1]), y0, Math.max(1, X(this.t[i]) - X(this.t[i - 1])), y1 - y0);
    }
    g.globalAlpha = 1;
    // axes
    g.strokeStyle = "#9aa1ad";
    g.lineWidth = 1;
    g.strokeRect(x0, y0, x1 - x0, y1 - y0);
    g.fillStyle = "#3b4252";
    g.font = "11px system-ui, sans-serif";
    g.fillText(panel.ylabel, x0, 11);
    g.textAlign = "right";
    g.fillText(fmt(hi - margin), x0 - 4, y0 + 8);
    g.fillText(fmt(lo + margin), x0 - 4, y1);
    g.textAlign = "left";
    g.fillText("0", x0, hgt - 4);
    g.textAlign = "right";
    g.fillText(`${T < 10 ? T.toFixed(1) : T.toFixed(0)} s`, x1, hgt - 4);
    g.textAlign = "left";
    canvas.dataset.span = T.toFixed(2);
    // thresholds and references: dashed lines; their labels after the curves (below)
    g.setLineDash([5, 4]);
    const labels = [];
    for (const [v, name] of thresholds) {
      g.strokeStyle = "#555";
      line(g, x0, Y(v), x1, Y(v));
      labels.push({y: Y(v), text: `${name} ${fmt(v)}${panel.feature_unit ? ` ${panel.feature_unit}` : ""}`, colour: "#444"});
    }
    for (const r of panel.references) {
      g.strokeStyle = r.colour;
      line(g, x0, Y(r.value), x1, Y(r.value));
      labels.push({y: Y(r.value), text: r.label, colour: r.colour});
    }
    g.setLineDash([]);
    // series
    for (const ln of lines) {
      const k = this.index.get(ln.series);
      g.strokeStyle = ln.colour === "black" ? "#1d2330" : ln.colour;
      g.lineWidth = 1.6;
      g.beginPath();
      let started = false;
      for (let i = 0; i < this.t.length; i++) {
        const v = this.values[i][k];
        if (v === null) { started = false; continue; }
        const px = X(this.t[i]);
        const py = Y(v * ln.scale);
        if (started) g.lineTo(px, py);
        else g.moveTo(px, py);
        started = true;
      }
      g.stroke();
    }
    // labels on a white box at the right edge, stacked apart, over the curves
    const tops = spreadLabels(labels.map((l) => l.y - 10), y0 + 1, y1 - 11);
    canvas.dataset.labels = JSON.stringify(labels.map((l, i) => [l.text, Math.round(tops[i])]));
    labels.forEach((l, i) => {
      const w = g.measureText(l.text).width + 6;
      g.fillStyle = "rgba(255, 255, 255, 0.88)";
      g.fillRect(x1 - w - 2, tops[i], w, 12);
      g.fillStyle = l.colour;
      g.fillText(l.text, x1 - w + 1, tops[i] + 10);
    });
  }
}

function line(g, ax, ay, bx, by) {
  g.beginPath();
  g.moveTo(ax, ay);
  g.lineTo(bx, by);
  g.stroke();
}

function fmt(v) {
  const a = Math.abs(v);
  return a >= 100 ? v.toFixed(0) : a >= 1 ? v.toFixed(1) : v.toFixed(2);
}
