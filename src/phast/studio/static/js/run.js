// The run view: start a trial (tree, scene, simulation, operator), watch its stream — the
// 3D scene, the tree's node states lit live, the task's features — and read its report.
// With the operator "you", the keyboard or a gamepad (the browser's Gamepad API) is sent
// over the run's websocket; the server passes it through the same input stage and watchdog
// as every device (docs/design.md §12 and docs/design.md §13).

import {api} from "./api.js";
import {$, h, setOptions} from "./dom.js";
import {Plots} from "./plots.js";
import {SceneView} from "./scene3d.js";

const INPUT_HZ = 30;
// The keys of phast teleop's keyboard (docs/design.md §12; the table the server sends is the
// one phast teleop prints): axis index, sign of ux uy uz (world x forward, y left, z up);
// with Shift the same keys rotate about x, y, z (wx wy wz).
const AXIS_KEYS = {KeyW: [0, 1], KeyS: [0, -1], KeyA: [1, 1], KeyD: [1, -1], KeyR: [2, 1], KeyF: [2, -1]};
const STOP_KEYS = new Set(["KeyQ", "Escape"]);
const SHIFT_KEYS = new Set(["ShiftLeft", "ShiftRight"]);

/** The operator as a person reads it: "you (keyboard or gamepad)" for the page's own input
 * (the server names it browser:RUN_ID), a preset by its name. */
export function operatorLabel(name, browser = "browser") {
  return String(name).startsWith(`${browser}:`) || name === browser ? "you (keyboard or gamepad)" : `${name} (simulated)`;
}

/** The share of full speed of a key held ``heldS`` seconds: the keyboard device's ramp. */
export function keySpeed(heldS, ramp) {
  if (!ramp || ramp.seconds <= 0 || heldS >= ramp.seconds) return 1;
  return ramp.start + ((1 - ramp.start) * Math.max(0, heldS)) / ramp.seconds;
}

/** "0.31 m forward, 0.05 m left, 0.10 m down (0.33 m away)": ``d`` from the object to a target. */
export function offsetText(d) {
  const words = [[d[0], "forward", "back"], [d[1], "left", "right"], [d[2], "up", "down"]]
    .filter(([v]) => Math.abs(v) >= 0.005).map(([v, plus, minus]) => `${Math.abs(v).toFixed(2)} m ${v > 0 ? plus : minus}`);
  const dist = Math.hypot(d[0], d[1], d[2]);
  return `${words.join(", ") || "here"} (${dist.toFixed(2)} m away)`;
}
const STATUS_CLASS = ["st-0", "st-1", "st-2", "st-3"];

export class RunView {
  constructor({options, scene, editorTree, onStatus}) {
    this.options = options;
    this.scene = scene; // () => the chosen scene
    this.editorTree = editorTree; // () => {path, xml} of the editor's tree
    this.status = onStatus;
    this.ws = null;
    this.run = null; // {id, operator}
    this.state = "none";
    this.keys = new Map(); // code → when it was pressed (ms)
    this.shift = false;
    this.frameTimes = [];
    this.received = {frames: 0, first: 0, last: 0, maxGapMs: 0}; // what benchmarks/studio_stream.py reads
    this.el = {
      tree: $("#run-tree"), sim: $("#run-sim"), operator: $("#run-operator"), start: $("#run-start"),
      pause: $("#run-pause"), stop: $("#run-stop"), reset: $("#run-reset"), state: $("#run-state"),
      phase: $("#run-phase"), time: $("#run-time"), history: $("#phase-history"), nodes: $("#run-tree-view"),
      readout: $("#readout"), help: $("#you-help"), inputNow: $("#input-now"), end: $("#run-end"),
      verdict: $("#run-verdict"), report: $("#report"), canvas: $("#scene3d"), hint: $("#run-hint"),
    };
    setOptions(this.el.sim, options.sims.map((s) => [s, s]));
    setOptions(this.el.operator, [...options.operators.map((o) => [o.name, `${o.name} (simulated)`]),
      [options.browser, "you (keyboard or gamepad)"]]);
    this.el.operator.value = options.operators.some((o) => o.name === "joystick") ? "joystick" : options.operators[0]?.name;
    this.view3d = new SceneView(this.el.canvas);
    this.plots = new Plots($("#plots"));
    this.el.start.addEventListener("click", () => this.start());
    this.el.pause.addEventListener("click", () => this.send({type: this.state === "paused" ? "resume" : "pause"}));
    this.el.stop.addEventListener("click", () => this.send({type: "stop"}));
    this.el.reset.addEventListener("click", () => this.reset());
    this.el.operator.addEventListener("change", () => this.showHelp());
    window.addEventListener("keydown", (e) => this.key(e, true));
    window.addEventListener("keyup", (e) => this.key(e, false));
    window.addEventListener("blur", () => { this.keys.clear(); this.shift = false; });
    this.renderKeyTable();
    setInterval(() => this.sendInput(), 1000 / INPUT_HZ);
    this.showHelp();
    this.setState("none");
  }

  async refreshTrees(current) {
    const trees = await api.trees();
    setOptions(this.el.tree, [["@editor", "the editor's tree"], ...trees.map((t) => [t.path, t.path]),
      ...this.options.baselines.map((b) => [b, `${b} (baseline)`])]);
    if (current) this.el.tree.value = current;
  }

  showHelp() {
    this.el.help.hidden = this.el.operator.value !== this.options.browser;
  }

  /** The keyboard's keys, as phast teleop prints them (one table for both). */
  renderKeyTable() {
    const table = $("#key-table");
    if (!table) return;
    table.replaceChildren(...(this.options.keys || []).map(([keys, what]) => h("tr", {},
      h("th", {}, keys), h("td", {}, what))));
  }

  setState(state) {
    this.state = state;
    const live = state === "running" || state === "paused" || state === "ready";
    this.el.start.disabled = live;
    this.el.pause.disabled = !(state === "running" || state === "paused");
    this.el.pause.textContent = state === "paused" ? "Resume" : "Pause";
    this.el.stop.disabled = !live;
    this.el.reset.disabled = state === "none";
    for (const el of [this.el.tree, this.el.sim, this.el.operator]) el.disabled = live;
    this.el.state.dataset.state = state;
    this.renderState();
  }

  renderState() {
    const fps = this.fps();
    this.el.state.dataset.fps = fps.toFixed(1);
    const what = {none: "no run", ready: "starting…", running: "running", paused: "paused", done: "over", failed: "failed"}[this.state];
    this.el.state.textContent = this.state === "running" ? `${what} · ${fps.toFixed(0)} frames/s` : what;
  }

  fps() {
    const ts = this.frameTimes;
    if (ts.length < 2) return 0;
    return ((ts.length - 1) * 1000) / (ts.at(-1) - ts[0]);
  }

  async start() {
    this.reset();
    const choice = this.el.tree.value;
    const body = {sim: this.el.sim.value, operator: this.el.operator.value, scene: this.scene().path};
    if (choice === "@editor") {
      const {path, xml} = this.editorTree();
      body.tree = path || "editor.xml";
      body.xml = xml;
    } else {
      body.tree = choice;
    }
    this.setState("ready");
    try {
      const {id} = await api.createRun(body);
      this.run = {id, operator: body.operator};
      this.connect(id);
      if (body.operator === this.options.browser) this.el.canvas.focus();
    } catch (err) {
      this.setState("failed");
      this.status(`cannot start: ${err.message}`, true);
    }
  }

  connect(id) {
    const ws = api.runSocket(id);
    this.ws = ws;
    ws.addEventListener("message", (e) => this.receive(JSON.parse(e.data)));
    ws.addEventListener("close", () => {
      if (this.ws === ws) this.ws = null;
      if (this.state === "running" || this.state === "paused") this.status("the run's connection closed", true);
    });
  }

  send(message) {
    if (this.ws && this.ws.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(message));
  }

  reset() {
    if (this.ws) {
      this.send({type: "stop"});
      this.ws.close();
      this.ws = null;
    }
    this.run = null;
    this.frameTimes = [];
    this.received = {frames: 0, first: 0, last: 0, maxGapMs: 0};
    this.started = null;
    this.el.end.hidden = true;
    this.el.report.removeAttribute("src");
    this.el.history.replaceChildren();
    this.el.nodes.replaceChildren();
    this.el.phase.textContent = "—";
    this.el.phase.dataset.phase = "";
    this.el.time.textContent = "";
    this.el.readout.textContent = "";
    this.el.hint.hidden = true;
    this.el.hint.dataset.kind = "";
    this.plots.clear();
    this.setState("none");
  }

  receive(m) {
    switch (m.type) {
      case "status": this.setState(m.state); break;
      case "start": this.onStart(m); break;
      case "frame": this.onFrame(m); break;
      case "event": if (m.kind === "phase") this.enterPhase(m.data.phase, m.t); break;
      case "end": this.onEnd(m); break;
      case "report":
        if (m.url) this.el.report.src = m.url;
        else this.status(m.error || "no report", true);
        this.el.end.dataset.report = m.url ? "ready" : "none";
        break;
      case "error":
        this.status(m.message, true);
        if (this.state === "ready" || this.state === "running") this.setState("failed");
        break;
      default: break;
    }
  }

  onStart(m) {
    this.started = m;
    this.view3d.setScene(m);
    this.plots.setup(m);
    const rows = m.nodes.map((n) => h("div", {
      class: `run-node ${n.kind} st-0`, "data-slot": n.slot, "data-name": n.name, "data-kind": n.kind,
    }, h("span", {class: "dot"}), n.kind === "phase" ? h("span", {class: "swatch", style: `color:${m.phase_colours[n.phase]}`}, "■") : null,
    h("span", {}, n.name), n.id && n.kind !== "phase" ? h("span", {class: "nm"}, ` ${n.id}`) : null));
    const legend = h("div", {class: "state-legend", "aria-label": "node states"},
      ...[["st-1", "succeeded"], ["st-2", "failed"], ["st-3", "running"], ["st-0", "not ticked"]].map(([cls, text]) =>
        h("span", {class: `legend-item ${cls}`, "data-state": text}, h("span", {class: "dot"}), text)),
      h("span", {class: "legend-item legend-active", "data-state": "active phase"}, "active phase"));
    this.el.nodes.replaceChildren(h("h2", {}, `${m.controller} · ${m.sim} · ${operatorLabel(m.operator, this.options.browser)}`),
      legend, ...rows);
    this.nodeRows = rows;
  }

  onFrame(f) {
    const now = performance.now();
    const got = this.received;
    if (got.frames) got.maxGapMs = Math.max(got.maxGapMs, now - got.last);
    else got.first = now;
    got.frames += 1;
    got.last = now;
    this.frameTimes.push(now);
    while (this.frameTimes.length > 2 && now - this.frameTimes[0] > 2000) this.frameTimes.shift();
    const m = this.started;
    if (!m) return;
    this.view3d.update(f);
    this.plots.push(f);
    f.status.forEach((s, slot) => {
      const row = this.nodeRows[slot];
      if (!row) return;
      row.classList.remove(...STATUS_CLASS, "active");
      row.classList.add(STATUS_CLASS[s] || "st-0");
    });
    const phaseNode = m.nodes.find((n) => n.kind === "phase" && n.phase === f.active);
    if (phaseNode) this.nodeRows[phaseNode.slot]?.classList.add("active");
    const name = f.phase ?? (f.active < 0 && f.k > 0 ? "none — the robot holds" : "—");
    this.showHint(f, m);
    this.el.phase.textContent = name;
    this.el.phase.dataset.phase = f.phase ?? "";
    this.el.phase.style.color = f.active >= 0 ? m.phase_colours[f.active] : "";
    this.el.time.textContent = `t = ${f.t.toFixed(2)} s of ${m.duration_s.toFixed(0)} s${f.ok ? "" : " · holding: no usable input"}`;
    const pose = f.poses[m.controlled];
    const live = m.series.map((s, i) => (f.sample[i] === null ? "" : `${s.label} ${f.sample[i].toFixed(s.digits)} ${s.unit}`)).filter(Boolean);
    const toward = (m.targets || []).filter((name) => f.poses[name]).map((name) => {
      const p = f.poses[name];
      return `${name}: ${offsetText([p[0] - pose[0], p[1] - pose[1], p[2] - pose[2]])}`;
    });
    this.el.readout.textContent = [`${m.controlled} at (${pose.slice(0, 3).map((v) => v.toFixed(3)).join(", ")}) m`,
      ...toward, ...live].join(" · ");
    this.el.readout.dataset.toward = toward.join(" · ");
    Object.assign(this.el.readout.dataset, {x: pose[0], y: pose[1], z: pose[2], t: f.t, k: f.k});
    this.renderState();
  }

  /** Say in words why the robot does not follow the input: no phase is active, or the active
   * phase turns this input into no motion (what its SCANs answer to, from the start message). */
  showHint(f, m) {
    let text = "";
    let kind = "";
    if (f.active < 0 && f.k > 0) {
      kind = "no-phase";
      text = `No phase is active: the tree has no phase for this state, so the robot holds whatever you do. The checker's coverage-gap (or start-in-gap) finding shows where; add a phase for it, or end the tree with a phase without conditions.`;
    } else if (f.ignored && f.active >= 0) {
      kind = "ignored";
      const how = (m.phase_hints || [])[f.active];
      text = `Phase ${f.phase} does not move the ${m.controlled} for this input${how ? `: ${how}` : "."}`;
    }
    this.el.hint.hidden = !text;
    this.el.hint.textContent = text;
    this.el.hint.dataset.kind = kind;
  }

  enterPhase(name, t) {
    const m = this.started;
    const k = m ? m.phases.indexOf(name) : -1;
    const chip = h("li", {"data-phase": name ?? "", style: `background:${k >= 0 ? m.phase_colours[k] : m?.no_phase_colour ?? "#999"}`},
      `${name ?? "none"} @ ${t.toFixed(1)} s`);
    this.el.history.append(chip);
  }

  onEnd(m) {
    this.lastResult = m.result;
    this.setState("done");
    this.el.end.hidden = false;
    const r = m.result;
    if (m.stopped) {
      this.el.verdict.textContent = r ? `Stopped: ${m.reason} — report below` : `Stopped: ${m.reason}`;
    } else {
      this.el.verdict.textContent = r
        ? `${r.success ? "Success" : "Not done"}: ${r.reason} after ${r.time_s.toFixed(1)} s — report below`
        : `Stopped: ${m.reason}`;
    }
    this.el.end.dataset.success = String(Boolean(m.success));
    this.el.end.dataset.stopped = String(Boolean(m.stopped));
  }

  // --- the operator "you" ------------------------------------------------------------------

  key(e, down) {
    if ($("#view-run").hidden) return;
    if (!(e.code in AXIS_KEYS) && !STOP_KEYS.has(e.code) && !SHIFT_KEYS.has(e.code)) return;
    if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
    if (!this.run || this.run.operator !== this.options.browser) return;
    e.preventDefault();
    this.shift = e.shiftKey;
    if (STOP_KEYS.has(e.code)) {
      if (down && (this.state === "running" || this.state === "paused")) this.send({type: "stop"});
      return;
    }
    if (!(e.code in AXIS_KEYS)) return;
    if (down && !this.keys.has(e.code)) this.keys.set(e.code, performance.now());
    else if (!down) this.keys.delete(e.code);
  }

  axes() {
    const u = [0, 0, 0, 0, 0, 0];
    const now = performance.now();
    for (const [code, since] of this.keys) {
      const [axis, sign] = AXIS_KEYS[code];
      u[axis + (this.shift ? 3 : 0)] += sign * keySpeed((now - since) / 1000, this.options.key_ramp);
    }
    const pads = navigator.getGamepads ? [...navigator.getGamepads()].filter(Boolean) : [];
    const pad = pads[0];
    if (pad && pad.axes.length >= 2) {
      u[0] += -pad.axes[1];
      u[1] += -pad.axes[0];
      if (pad.axes.length >= 4) u[2] += -pad.axes[3];
    }
    return u.map((v) => Math.max(-1, Math.min(1, v)));
  }

  sendInput() {
    if (!this.run || this.run.operator !== this.options.browser) return;
    if (this.state !== "running" && this.state !== "paused") return;
    const axes = this.axes();
    this.send({type: "input", axes, buttons: []});
    this.el.inputNow.textContent = `sent: ${axes.map((v) => v.toFixed(1)).join(" ")}`;
  }
}
