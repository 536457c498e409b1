// The editor: a PHAST tree as phases in priority order, each with its Conditions ("when")
// and SCANs ("do"); the palette to drag from; port forms; the checker's findings on the
// nodes; the phase map; undo, redo, open, save and templates.

import {api} from "./api.js";
import {$, h, richText, setOptions} from "./dom.js";
import {History} from "./history.js";
import * as M from "./model.js";
import {OP_SYMBOL, portField} from "./ports.js";

const CHECK_DELAY_MS = 250;
const SYMBOL = {Condition: "Condition", Action: "SCAN"};

/** A checker's fix in the page's words: the file's XML is the page's forms and lanes here. */
export function pageHint(hint) {
  if (!hint) return "";
  let m = /^add (\w+)="\.\.\."\s*(.*)$/.exec(hint);
  if (m) return `set ${m[1]} in the node's form${m[2] ? ` ${m[2]}` : ""}`;
  m = /^write the value itself, e\.g\. (\w+)="(.*)"$/.exec(hint);
  if (m) return `type the value itself into ${m[1]} (e.g. ${m[2]})`;
  if (/^add a <Sequence> per phase/.test(hint)) return "drop a Condition or SCAN below the phases to make a phase";
  m = /^add a SCAN \((.*)\)$/.exec(hint);
  if (m) return `add a SCAN to the phase's "do" lane (${m[1]}): click it in the palette or drag it there`;
  if (hint === "remove the attribute") return "remove it (in the XML view: the form has no such port)";
  return hint.replace(/<Sequence>/g, "phase").replace(/<([A-Za-z]+)>/g, "$1");
}

export class Editor {
  constructor({palette, modelXml, colours, scene, onStatus, onSaved}) {
    this.palette = palette;
    this.modelXml = modelXml;
    this.colours = colours;
    this.scene = scene; // () => {path, objects} of the chosen scene
    this.status = onStatus;
    this.onSaved = onSaved;
    this.tree = M.emptyTree();
    this.path = "";
    this.dirty = false;
    this.unsupported = null; // {reason, xml, check}
    this.selected = {kind: "root", uid: null};
    this.history = new History();
    this.findings = new Map(); // "root" | uid → [diagnostic]
    this.result = null;
    this.checkSeq = 0;
    this.checkTimer = 0;
    this.dragging = null; // {kind: "palette"|"node"|"phase", id|uid}
    this.mapUrl = null;
    this.lastEdit = {key: null, at: 0};
    this.el = {
      palette: $("#palette"), tree: $("#tree"), inspector: $("#inspector"), xml: $("#xml-view"),
      diagnostics: $("#diagnostics"), summary: $("#check-summary"), map: $("#phase-map"),
      mapNote: $("#map-note"), fileName: $("#file-name"), undo: $("#undo"), redo: $("#redo"),
      showXml: $("#show-xml"), savePath: $("#save-path"),
    };
    this.el.map.title = "open the phase map at full size";
    this.el.map.tabIndex = 0;
    this.el.map.addEventListener("click", () => this.openMap());
    this.el.map.addEventListener("keydown", (e) => { if (e.key === "Enter" || e.key === " ") { e.preventDefault(); this.openMap(); } });
    $("#map-close")?.addEventListener("click", () => $("#map-dialog").close());
    this.renderPalette();
    this.bind();
    this.render();
  }

  // --- wiring ----------------------------------------------------------------------------

  bind() {
    $("#undo").addEventListener("click", () => this.undo());
    $("#redo").addEventListener("click", () => this.redo());
    $("#save").addEventListener("click", () => this.save(this.path || this.el.savePath.value.trim()));
    $("#save-as").addEventListener("click", () => this.save(this.el.savePath.value.trim()));
    this.el.showXml.addEventListener("click", () => {
      const on = this.el.showXml.getAttribute("aria-pressed") !== "true";
      this.el.showXml.setAttribute("aria-pressed", String(on));
      this.renderXml();
    });
    document.addEventListener("keydown", (e) => {
      if ($("#view-editor").hidden) return;
      const typing = e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement;
      const mod = e.ctrlKey || e.metaKey;
      if (mod && e.key.toLowerCase() === "z" && !typing) {
        e.preventDefault();
        if (e.shiftKey) this.redo();
        else this.undo();
      } else if (mod && e.key.toLowerCase() === "y" && !typing) {
        e.preventDefault();
        this.redo();
      } else if (mod && e.key.toLowerCase() === "s") {
        e.preventDefault();
        this.save(this.path || this.el.savePath.value.trim());
      } else if ((e.key === "Delete" || e.key === "Backspace") && !typing) {
        this.deleteSelected();
      }
    });
  }

  // --- loading and saving ------------------------------------------------------------------

  /** Show ``xml`` (a file's text or a template's), named ``path`` ("" for a new tree). */
  loadXml(xml, path = "") {
    const parsed = M.parseTree(xml);
    this.history.reset();
    this.path = path;
    this.dirty = false;
    this.el.savePath.value = path;
    if (parsed.unsupported) {
      this.unsupported = {reason: parsed.unsupported, xml};
      this.tree = M.emptyTree();
    } else {
      this.unsupported = null;
      this.tree = M.normalise(this.palette, parsed.tree);
    }
    this.selected = {kind: "root", uid: null};
    this.render();
    this.checkNow();
  }

  async open(path) {
    try {
      const data = await api.readTree(path, this.scene().path);
      this.loadXml(data.xml, data.path);
      this.status(`opened ${data.path}`);
    } catch (err) {
      this.status(`cannot open ${path}: ${err.message}`, true);
    }
  }

  xml() {
    return M.serialize(this.tree, this.palette, this.modelXml);
  }

  async save(path) {
    if (this.unsupported) {
      this.status("this file cannot be edited here (see the note); it is not saved", true);
      return;
    }
    if (!path) {
      this.status("give the file a name in the workspace, e.g. trees/my_tree.xml", true);
      this.el.savePath.focus();
      return;
    }
    const {xml, lines} = this.xml();
    try {
      const check = await api.saveTree(path, xml, this.scene().path);
      this.path = path;
      this.el.savePath.value = path;
      this.dirty = false;
      this.applyCheck(check, lines, ++this.checkSeq, xml);
      this.renderFileName();
      this.status(`saved ${path}${check.valid ? "" : " (the checker finds errors)"}`);
      this.onSaved?.(path);
    } catch (err) {
      this.status(`not saved: ${err.message}`, true);
    }
  }

  // --- edits -----------------------------------------------------------------------------

  /**
   * Change the tree with ``fn(tree)``: recorded for undo, re-drawn, re-checked. Edits of one
   * field typed in a row (``coalesce``, the field's key) are undone together.
   */
  edit(fn, {inspector = true, coalesce = null} = {}) {
    if (this.unsupported) return;
    const now = Date.now();
    if (!coalesce || coalesce !== this.lastEdit.key || now - this.lastEdit.at > 1500) {
      this.history.record(this.tree);
    }
    this.lastEdit = {key: coalesce, at: now};
    fn(this.tree);
    this.dirty = true;
    this.renderTree();
    if (inspector) this.renderInspector();
    this.renderFileName();
    this.scheduleCheck();
  }

  undo() {
    const prev = this.history.undo(this.tree);
    if (prev) this.restore(prev);
  }

  redo() {
    const next = this.history.redo(this.tree);
    if (next) this.restore(next);
  }

  restore(tree) {
    this.tree = tree;
    this.dirty = true;
    if (this.selected.uid && !M.findNode(tree, this.selected.uid) && !M.findPhase(tree, this.selected.uid)) {
      this.selected = {kind: "root", uid: null};
    }
    this.render();
    this.scheduleCheck();
  }

  select(kind, uid = null) {
    this.selected = {kind, uid};
    this.renderTree();
    this.renderInspector();
  }

  deleteSelected() {
    const {kind, uid} = this.selected;
    if (kind === "node") this.edit((t) => M.removeNode(t, uid));
    else if (kind === "phase") this.edit((t) => M.removePhase(t, uid));
    else return;
    this.select("root");
  }

  /** Drop what is being dragged into ``phaseUid`` before ``beforeUid`` (a node or null). */
  dropInPhase(phaseUid, beforeUid) {
    const d = this.dragging;
    if (!d) return;
    if (d.kind === "palette") {
      let made = null;
      this.edit((t) => {
        made = M.newNode(t, d.id, this.palette, this.scene());
        M.insertNode(this.palette, M.findPhase(t, phaseUid).phase, made, beforeUid);
      }, {inspector: false});
      this.select("node", made.uid);
    } else if (d.kind === "node") {
      this.edit((t) => M.moveNode(this.palette, t, d.uid, phaseUid, beforeUid));
    } else if (d.kind === "phase") {
      this.edit((t) => M.movePhase(t, d.uid, phaseUid));
    }
  }

  dropAsNewPhase() {
    const d = this.dragging;
    if (!d) return;
    if (d.kind === "phase") {
      this.edit((t) => M.movePhase(t, d.uid, null));
      return;
    }
    let made = null;
    this.edit((t) => {
      const node = d.kind === "palette" ? M.newNode(t, d.id, this.palette, this.scene()) : M.removeNode(t, d.uid)?.node;
      if (!node) return;
      made = node;
      M.addPhase(t, t.phases.length, [node]);
    }, {inspector: false});
    if (made) this.select("node", made.uid);
  }

  /**
   * Add a node of palette type ``id`` without dragging (a click or Enter on its card): into
   * the selected phase (or the phase of the selected node), else as a new last phase.
   */
  addFromPalette(id) {
    if (this.unsupported) return;
    const {kind, uid} = this.selected;
    const phaseUid = kind === "phase" ? uid : kind === "node" ? M.findNode(this.tree, uid)?.phase.uid : null;
    let made = null;
    this.edit((t) => {
      made = M.newNode(t, id, this.palette, this.scene());
      const target = phaseUid ? M.findPhase(t, phaseUid) : null;
      if (target) M.insertNode(this.palette, target.phase, made, null);
      else M.addPhase(t, t.phases.length, [made]);
    }, {inspector: false});
    this.select("node", made.uid);
    const where = phaseUid ? M.findNode(this.tree, made.uid)?.phase.name : "a new phase";
    this.status(`added ${id} ${made.name} to ${where}`);
  }

  openMap() {
    if (!this.mapUrl) return;
    const dialog = $("#map-dialog");
    $("#map-large").src = this.mapUrl;
    $("#map-large").classList.toggle("stale", this.el.map.classList.contains("stale"));
    if (typeof dialog.showModal === "function") dialog.showModal();
  }

  // --- checking --------------------------------------------------------------------------

  scheduleCheck() {
    clearTimeout(this.checkTimer);
    this.checkTimer = setTimeout(() => this.checkNow(), CHECK_DELAY_MS);
  }

  async checkNow() {
    clearTimeout(this.checkTimer);
    const seq = ++this.checkSeq;
    if (this.unsupported) {
      const file = this.path || "<editor>";
      try {
        const result = await api.check(this.unsupported.xml, file, this.scene().path);
        this.applyCheck(result, new Map(), seq, this.unsupported.xml);
      } catch (err) {
        this.status(`check failed: ${err.message}`, true);
      }
      return;
    }
    const {xml, lines} = this.xml();
    if (!this.tree.phases.length) {
      this.showEmpty(seq);
      return;
    }
    try {
      const result = await api.check(xml, this.path || "<editor>", this.scene().path);
      this.applyCheck(result, lines, seq, xml);
    } catch (err) {
      this.status(`check failed: ${err.message}`, true);
    }
  }

  applyCheck(result, lines, seq, xml) {
    if (seq !== this.checkSeq) return; // an older check answered late
    this.result = result;
    this.findings = new Map();
    const names = new Map();
    for (const p of this.tree.phases) {
      names.set(p.name, p.uid);
      for (const n of p.nodes) names.set(n.name, n.uid);
    }
    for (const d of [...result.errors.map((e) => ({...e, severity: "error"})),
      ...result.warnings.map((w) => ({...w, severity: "warning"}))]) {
      const at = lines.get(d.line);
      let key = "tree";
      if (at && at.kind === "phase") key = at.uid;
      else if (at && at.kind === "node") key = at.uid;
      else if (at && at.kind === "root") key = "root";
      else if (names.has(d.node)) key = names.get(d.node);
      else if (d.node === this.tree.root) key = "root";
      if (!this.findings.has(key)) this.findings.set(key, []);
      this.findings.get(key).push(d);
    }
    this.renderTree();
    this.renderDiagnostics();
    this.renderInspectorFindings();
    this.renderXml();
    this.drawMap(result.valid, xml, seq);
  }

  /** A tree without phases is a start, not an error: say what to do first. */
  showEmpty(seq) {
    if (seq !== this.checkSeq) return;
    this.result = null;
    this.findings = new Map();
    this.el.summary.className = "summary empty";
    this.el.summary.textContent = "An empty tree: click a node in the palette (or drag it here) to make the first phase.";
    this.el.diagnostics.replaceChildren();
    this.el.map.hidden = true;
    this.el.map.classList.remove("stale");
    this.el.mapNote.textContent = "The phase map appears once the tree has a phase.";
    this.renderTree();
    this.renderInspectorFindings();
    this.renderXml();
  }

  async drawMap(valid, xml, seq) {
    if (!valid) {
      // keep the last map, greyed: it is the map of the last valid tree, not of this one
      const shown = Boolean(this.mapUrl);
      this.el.map.hidden = !shown;
      this.el.map.classList.toggle("stale", shown);
      this.el.mapNote.textContent = shown
        ? "Greyed: the map of the tree before its errors. Fix them to redraw it."
        : "The phase map appears once the tree has no errors.";
      return;
    }
    try {
      const blob = await api.map(xml, this.scene().path);
      if (seq !== this.checkSeq) return;
      if (this.mapUrl) URL.revokeObjectURL(this.mapUrl);
      this.mapUrl = URL.createObjectURL(blob);
      this.el.map.src = this.mapUrl;
      this.el.map.hidden = false;
      this.el.map.classList.remove("stale");
      this.el.mapNote.textContent = "Which phase is active in every state (exact, from the checker). Click it to see it large.";
    } catch (err) {
      this.el.map.hidden = true;
      this.el.mapNote.textContent = `No phase map: ${err.message}`;
    }
  }

  // --- drawing ---------------------------------------------------------------------------

  render() {
    this.renderTree();
    this.renderInspector();
    this.renderFileName();
    this.renderXml();
  }

  renderFileName() {
    this.el.fileName.textContent = this.path || "new tree";
    this.el.fileName.classList.toggle("dirty", this.dirty);
    this.el.undo.disabled = !this.history.canUndo;
    this.el.redo.disabled = !this.history.canRedo;
  }

  renderXml() {
    const on = this.el.showXml.getAttribute("aria-pressed") === "true";
    this.el.xml.hidden = !on && !this.unsupported;
    this.el.xml.textContent = this.unsupported ? this.unsupported.xml : this.xml().xml;
  }

  renderPalette() {
    const groups = [["Condition", "Conditions — when is a phase active?"], ["Action", "SCANs — how is the input reshaped?"]];
    const out = [h("p", {class: "palette-hint"}, "Click a node (or press Enter on it) to add it to the selected phase, or a new phase when none is selected; or drag it where it goes.")];
    for (const [kind, title] of groups) {
      const types = this.palette.filter((t) => t.kind === kind);
      if (!types.length) continue;
      out.push(h("section", {class: "palette-group", "data-kind": kind}, h("h2", {}, title),
        ...types.map((t) => h("div", {
          class: `palette-card ${kind === "Action" ? "scan" : "condition"}`, draggable: "true",
          "data-id": t.id, title: `add ${t.id} (ports: ${t.ports.map((p) => p.name).join(", ")})`,
          tabindex: "0", role: "button", "aria-label": `add ${t.id}`,
          onclick: () => this.addFromPalette(t.id),
          onkeydown: (e) => { if (e.key === "Enter" || e.key === " ") { e.preventDefault(); this.addFromPalette(t.id); } },
          ondragstart: (e) => this.startDrag(e, {kind: "palette", id: t.id}),
          ondragend: () => this.endDrag(),
        }, h("div", {class: "id"}, t.id), h("div", {class: "desc"}, ...richText(t.description))))));
    }
    this.el.palette.replaceChildren(...out);
  }

  startDrag(e, what) {
    this.dragging = what;
    e.dataTransfer.effectAllowed = what.kind === "palette" ? "copy" : "move";
    e.dataTransfer.setData("text/plain", `${what.kind}:${what.id || what.uid}`);
    e.stopPropagation();
  }

  endDrag() {
    this.dragging = null;
    for (const el of document.querySelectorAll(".drop-target, .drop-before")) {
      el.classList.remove("drop-target", "drop-before");
    }
    if (this.treePending) {
      this.treePending = false;
      this.renderTree();
    }
  }

  /** Make ``el`` a drop target: ``accepts(dragging)`` says whether, ``drop(event)`` does it. */
  dropZone(el, accepts, drop, mark = el) {
    el.addEventListener("dragover", (e) => {
      if (!this.dragging || !accepts(this.dragging)) return;
      e.preventDefault();
      e.stopPropagation();
      e.dataTransfer.dropEffect = this.dragging.kind === "palette" ? "copy" : "move";
      mark.classList.add("drop-target");
    });
    el.addEventListener("dragleave", () => mark.classList.remove("drop-target"));
    el.addEventListener("drop", (e) => {
      if (!this.dragging || !accepts(this.dragging)) return;
      e.preventDefault();
      e.stopPropagation();
      drop(e);
      this.endDrag();
    });
  }

  badges(key) {
    const found = this.findings.get(key) || [];
    const errors = found.filter((d) => d.severity === "error").length;
    const warnings = found.length - errors;
    return [
      errors ? h("span", {class: "badge error", title: `${errors} error(s)`}, `${errors} error${errors > 1 ? "s" : ""}`) : null,
      warnings ? h("span", {class: "badge warning", title: `${warnings} warning(s)`}, `${warnings} warning${warnings > 1 ? "s" : ""}`) : null,
    ];
  }

  findingLines(key) {
    return (this.findings.get(key) || []).map((d) => h("p", {class: `finding ${d.severity}`, "data-rule": d.rule},
      h("b", {}, `${d.rule}: `), d.message));
  }

  flag(el, key) {
    const found = this.findings.get(key) || [];
    if (found.some((d) => d.severity === "error")) el.classList.add("has-error");
    else if (found.length) el.classList.add("has-warning");
    el.dataset.findings = found.map((d) => d.rule).join(" ");
    return el;
  }

  renderTree() {
    if (this.dragging) {
      // a check that answers during a drag must not replace the lanes under the pointer (the
      // drop would land on an element that saw no dragover): drawn when the drag ends
      this.treePending = true;
      return;
    }
    const tree = this.tree;
    const out = [];
    if (this.unsupported) {
      out.push(h("div", {class: "unsupported"}, h("b", {}, "Shown as XML: "), this.unsupported.reason,
        ". The checker's findings are listed on the right."));
      this.el.tree.replaceChildren(...out);
      return;
    }
    const root = this.flag(h("div", {
      class: `tree-root${this.selected.kind === "root" ? " selected" : ""}`, "data-kind": "root",
      onclick: () => this.select("root"),
    }, h("span", {class: "kind"}, "Fallback"), h("b", {class: "root-name"}, tree.root),
    h("span", {class: "kind"}, `tree ${tree.name} · phases in priority order: the first whose Conditions all hold is active`),
    ...this.badges("root"), ...this.badges("tree"), ...this.findingLines("root"), ...this.findingLines("tree")), "root");
    out.push(root);
    tree.phases.forEach((phase, index) => out.push(this.renderPhase(phase, index)));
    const zone = h("div", {class: "new-phase", "data-drop": "new-phase"},
      tree.phases.length ? "Drop a Condition or SCAN here for a new phase (lowest priority), or a phase to move it last"
        : "Drop a Condition or SCAN here to make the first phase");
    this.dropZone(zone, () => true, () => this.dropAsNewPhase());
    out.push(zone);
    this.el.tree.replaceChildren(...out);
  }

  renderPhase(phase, index) {
    const colour = this.colours[index % this.colours.length];
    const conds = phase.nodes.filter((n) => M.kindOf(this.palette, n.id) === "Condition");
    const scans = phase.nodes.filter((n) => M.kindOf(this.palette, n.id) !== "Condition");
    const selected = this.selected.kind === "phase" && this.selected.uid === phase.uid;
    const last = this.tree.phases.length - 1;
    const head = h("div", {
      class: "phase-head", draggable: "true",
      ondragstart: (e) => this.startDrag(e, {kind: "phase", uid: phase.uid}), ondragend: () => this.endDrag(),
      onclick: (e) => { e.stopPropagation(); this.select("phase", phase.uid); },
    }, h("span", {class: "rank", style: `background:${colour}`, title: "priority"}, String(index + 1)),
    h("span", {class: "name"}, phase.name),
    conds.length ? null : h("span", {class: "when-always"}, "always active when reached"),
    ...this.badges(phase.uid),
    h("span", {class: "actions"},
      h("button", {title: "higher priority", "aria-label": `move ${phase.name} up`, disabled: index === 0,
        onclick: (e) => { e.stopPropagation(); this.edit((t) => M.movePhase(t, phase.uid, t.phases[index - 1].uid)); }}, "↑"),
      h("button", {title: "lower priority", "aria-label": `move ${phase.name} down`, disabled: index === last,
        onclick: (e) => { e.stopPropagation(); this.edit((t) => M.movePhase(t, phase.uid, t.phases[index + 2]?.uid ?? null)); }}, "↓"),
      h("button", {title: "duplicate", "aria-label": `duplicate ${phase.name}`,
        onclick: (e) => { e.stopPropagation(); this.edit((t) => M.duplicatePhase(t, phase.uid)); }}, "copy"),
      h("button", {title: "delete", "aria-label": `delete ${phase.name}`,
        onclick: (e) => { e.stopPropagation(); this.edit((t) => M.removePhase(t, phase.uid)); if (selected) this.select("root"); }}, "✕")));
    const lane = (kind, nodes, title) => {
      const el = h("div", {class: `lane ${kind === "Condition" ? "conditions" : "scans"}`, "data-lane": kind},
        h("div", {class: "lane-title"}, title),
        ...(nodes.length ? nodes.map((n) => this.renderNode(phase, n)) : [h("div", {class: "lane-empty"},
          kind === "Condition" ? "no conditions" : "no SCAN yet: a phase needs one")]));
      this.dropZone(el, (d) => d.kind !== "phase", (e) => {
        const over = e.target.closest(".node");
        const before = over && over.dataset.kind === this.draggedKind() ? over.dataset.uid : null;
        this.dropInPhase(phase.uid, before);
      });
      return el;
    };
    const el = this.flag(h("div", {class: `phase${selected ? " selected" : ""}`, "data-uid": phase.uid, "data-name": phase.name},
      head, h("div", {class: "lanes"}, lane("Condition", conds, "when"), lane("Action", scans, "do")),
      ...this.findingLines(phase.uid)), phase.uid);
    this.dropZone(head, (d) => d.kind === "phase" || d.kind === "palette" || d.kind === "node",
      () => this.dropInPhase(phase.uid, null), head);
    return el;
  }

  draggedKind() {
    const d = this.dragging;
    if (!d) return null;
    if (d.kind === "palette") return M.kindOf(this.palette, d.id);
    if (d.kind === "node") return M.kindOf(this.palette, M.findNode(this.tree, d.uid)?.node.id);
    return null;
  }

  renderNode(phase, node) {
    const kind = M.kindOf(this.palette, node.id);
    const selected = this.selected.kind === "node" && this.selected.uid === node.uid;
    const ports = Object.entries(node.ports).map(([k, v]) => (k === "op" && OP_SYMBOL[v] ? `${OP_SYMBOL[v]}` : `${k}=${v}`)).join(" ");
    return this.flag(h("div", {
      class: `node ${kind === "Condition" ? "condition" : "scan"}${selected ? " selected" : ""}`, draggable: "true",
      "data-uid": node.uid, "data-id": node.id, "data-name": node.name, "data-kind": kind || "",
      ondragstart: (e) => this.startDrag(e, {kind: "node", uid: node.uid}), ondragend: () => this.endDrag(),
      onclick: (e) => { e.stopPropagation(); this.select("node", node.uid); },
    }, h("div", {class: "node-line"}, h("span", {class: "id"}, node.id || "?"), h("span", {class: "nm"}, node.name),
      ...this.badges(node.uid),
      h("span", {class: "actions"},
        h("button", {title: "duplicate", "aria-label": `duplicate ${node.name}`,
          onclick: (e) => { e.stopPropagation(); this.edit((t) => M.duplicateNode(this.palette, t, node.uid)); }}, "copy"),
        h("button", {title: "delete", "aria-label": `delete ${node.name}`,
          onclick: (e) => { e.stopPropagation(); this.edit((t) => M.removeNode(t, node.uid)); if (selected) this.select("root"); }}, "✕"))),
    h("div", {class: "ports"}, ports || "(ports not set)"), ...this.findingLines(node.uid)), node.uid);
  }

  renderDiagnostics() {
    const r = this.result;
    if (!r) return;
    const n = r.errors.length;
    const w = r.warnings.length;
    this.el.summary.className = `summary ${r.valid ? "ok" : "bad"}`;
    this.el.summary.textContent = r.valid
      ? `valid: ${r.phases.length} phase${r.phases.length === 1 ? "" : "s"}${w ? `, ${w} warning${w > 1 ? "s" : ""}` : ", no findings"}`
      : `invalid: ${n} error${n === 1 ? "" : "s"}${w ? `, ${w} warning${w > 1 ? "s" : ""}` : ""}`;
    const items = [...r.errors.map((d) => ["error", d]), ...r.warnings.map((d) => ["warning", d])];
    this.el.diagnostics.replaceChildren(...items.map(([sev, d]) => h("li", {
      class: sev, "data-rule": d.rule, "data-node": d.node,
      onclick: () => this.selectByName(d.node),
    }, h("span", {class: "rule"}, `${d.rule} `), d.node ? h("b", {}, `${d.node}: `) : null, d.message,
    d.hint ? h("div", {class: "hint"}, `fix: ${pageHint(d.hint)}`) : null)));
  }

  selectByName(name) {
    for (const p of this.tree.phases) {
      if (p.name === name) return this.select("phase", p.uid);
      for (const n of p.nodes) if (n.name === name) return this.select("node", n.uid);
    }
    return this.select("root");
  }

  renderInspector() {
    const {kind, uid} = this.selected;
    const box = this.el.inspector;
    if (this.unsupported) {
      box.replaceChildren(h("h2", {}, "Inspector"), h("p", {class: "summary"}, "Nothing to edit: this file is shown as XML."));
      return;
    }
    if (kind === "node") {
      const found = M.findNode(this.tree, uid);
      if (found) return this.renderNodeInspector(found.node);
    }
    if (kind === "phase") {
      const found = M.findPhase(this.tree, uid);
      if (found) return this.renderPhaseInspector(found.phase, found.index);
    }
    const nameField = (label, key) => this.textField(label, this.tree[key], (v) => this.edit((t) => { t[key] = v; }, {inspector: false, coalesce: `tree.${key}`}));
    box.replaceChildren(h("h2", {}, "Tree"), nameField("tree ID", "name"), nameField("root Fallback name", "root"),
      h("p", {class: "summary"}, "Select a phase or a node to edit it."), h("div", {class: "findings-here"}));
    this.renderInspectorFindings();
  }

  renderPhaseInspector(phase, index) {
    const name = this.textField("phase name", phase.name, (v) => this.edit((t) => { M.findPhase(t, phase.uid).phase.name = v; }, {inspector: false, coalesce: `${phase.uid}.name`}));
    this.el.inspector.replaceChildren(h("h2", {}, `Phase ${index + 1} of ${this.tree.phases.length}`), name,
      h("p", {class: "summary"}, "Active when all its Conditions hold and no phase above it is active; its SCANs then reshape the input, composed in order."),
      h("div", {class: "findings-here"}));
    this.renderInspectorFindings();
  }

  renderNodeInspector(node) {
    const type = M.typeOf(this.palette, node.id);
    const box = this.el.inspector;
    const name = this.textField("name", node.name, (v) => this.edit((t) => { M.findNode(t, node.uid).node.name = v; }, {inspector: false, coalesce: `${node.uid}.name`}));
    if (!type) {
      box.replaceChildren(h("h2", {}, "Node"), h("div", {class: "title"}, node.id || "?"),
        h("p", {class: "finding error"}, "Not a node type of the palette: the checker says which are."), name,
        h("div", {class: "findings-here"}));
      this.renderInspectorFindings();
      return;
    }
    const scene = this.scene();
    const fields = type.ports.map((port) => portField(port, node.ports, scene, (value) => {
      this.edit((t) => {
        const n = M.findNode(t, node.uid).node;
        if (value === null) delete n.ports[port.name];
        else n.ports[port.name] = value;
      }, {inspector: false, coalesce: `${node.uid}.${port.name}`});
      if (type.ports.some((p) => p.keypoint_of === port.name)) this.renderInspector();
    }));
    box.replaceChildren(h("h2", {}, SYMBOL[type.kind] || type.kind), h("div", {class: "title"}, type.id),
      h("div", {class: "desc"}, ...richText(type.description)), name, ...fields, h("div", {class: "findings-here"}));
    this.renderInspectorFindings();
  }

  renderInspectorFindings() {
    const slot = this.el.inspector.querySelector(".findings-here");
    if (!slot) return;
    const {kind, uid} = this.selected;
    const key = kind === "root" ? "root" : uid;
    slot.replaceChildren(...this.findingLines(key), ...(kind === "root" ? this.findingLines("tree") : []));
  }

  textField(label, value, onValid) {
    const id = `field-${label.replace(/\W+/g, "-")}`;
    const error = h("div", {class: "error", role: "alert"});
    const input = h("input", {id, value, spellcheck: "false", autocomplete: "off"});
    input.addEventListener("input", () => {
      const v = input.value.trim();
      const bad = v === "" ? `${label} must not be empty` : /["<>&]/.test(v) ? `${label} cannot hold " < > &` : "";
      input.classList.toggle("invalid", Boolean(bad));
      error.textContent = bad;
      if (!bad) onValid(v);
    });
    return h("div", {class: "port", "data-field": label}, h("label", {for: id}, label), input, error);
  }
}

/** Fill the open and template menus; ``onOpen(path)`` and ``onTemplate(xml)`` act on a choice. */
export async function fillMenus(sceneName, {onOpen, onTemplate}) {
  const open = $("#open-select");
  const tpl = $("#template-select");
  const refresh = async () => {
    const trees = await api.trees();
    setOptions(open, [["", "workspace file…"], ...trees.map((t) => [t.path, t.path])], false);
  };
  await refresh();
  open.onfocus = refresh;
  open.onchange = () => {
    if (open.value) onOpen(open.value);
    open.value = "";
  };
  const templates = await api.templates(sceneName);
  setOptions(tpl, [["", "from a template…"], ...templates.map((t) => [t.key, t.title])], false);
  tpl.onchange = () => {
    const t = templates.find((x) => x.key === tpl.value);
    if (t) onTemplate(t.xml, t.title);
    tpl.value = "";
  };
  return refresh;
}
