// Live plots of the task's features: one canvas per panel the task declares (its series,
// the tree's thresholds on the panel's feature as dashed lines, the task's reference lines),
// over the trial's time, the background shaded by the active phase.

import {h} from "./dom.js";

const PAD = {left: 46, right: 8, top: 16, bottom: 18};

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
    const T = Math.max(this.duration || 1, this.t.at(-1) || 0);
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
    g.fillText(`${T.toFixed(0)} s`, x1 - 24, hgt - 4);
    // thresholds and references
    g.setLineDash([5, 4]);
    for (const [v, name] of thresholds) {
      g.strokeStyle = "#555";
      line(g, x0, Y(v), x1, Y(v));
      g.fillStyle = "#555";
      g.fillText(`${name} ${fmt(v)}${panel.feature_unit ? ` ${panel.feature_unit}` : ""}`, x0 + 4, Y(v) - 2);
    }
    for (const r of panel.references) {
      g.strokeStyle = r.colour;
      line(g, x0, Y(r.value), x1, Y(r.value));
      g.fillStyle = r.colour;
      g.fillText(r.label, x1 - 90, Y(r.value) - 2);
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
