// The editor's tree: a PHAST tree as plain data, read from and written to BT.CPP v4 XML
// (docs/design.md §4). A tree is {name, root, phases: [{uid, name, nodes: [{uid, id, name,
// ports}]}]}: phases in priority order; in each phase its Conditions, then its SCANs (the
// editor keeps them in that order, rule 4). Port values are the text written in the file;
// a port left out takes its declared default.

let counter = 0;
export const uid = () => `u${++counter}`;

const CONTROL_TAGS = new Set(["Fallback", "ReactiveFallback"]);
const PHASE_TAGS = new Set(["Sequence", "ReactiveSequence"]);
const EXPLICIT_LEAVES = new Set(["Condition", "Action", "SyncAction"]);
const METADATA = new Set(["name", "ID", "_description", "_uid", "_fullpath"]);

export function emptyTree(name = "Activity") {
  return {name, root: "phases", phases: []};
}

/** The palette entry of a node type, or undefined. */
export const typeOf = (palette, id) => palette.find((t) => t.id === id);

/** "Condition" or "Action" (a SCAN); undefined for an unknown type. */
export const kindOf = (palette, id) => typeOf(palette, id)?.kind;

/**
 * Read a tree from XML. Returns {tree} or {unsupported: reason} for a file the editor cannot
 * show as phases (not XML, SubTrees, includes, nesting the rules do not allow).
 */
export function parseTree(text) {
  const doc = new DOMParser().parseFromString(text, "application/xml");
  if (doc.getElementsByTagName("parsererror").length) {
    return {unsupported: "the file is not well-formed XML"};
  }
  const root = doc.documentElement;
  if (root.tagName !== "root") return {unsupported: `the top element is <${root.tagName}>, not <root>`};
  if ([...root.children].some((c) => c.tagName === "include")) {
    return {unsupported: "the file includes other files; edit it as XML"};
  }
  const trees = [...root.children].filter((c) => c.tagName === "BehaviorTree");
  const mainId = root.getAttribute("main_tree_to_execute");
  const main = mainId ? trees.find((t) => t.getAttribute("ID") === mainId) : trees.length === 1 ? trees[0] : null;
  if (!main) return {unsupported: trees.length ? "several trees and no main_tree_to_execute" : "no <BehaviorTree>"};
  const control = main.firstElementChild;
  if (!control || !CONTROL_TAGS.has(control.tagName) || main.children.length !== 1) {
    return {unsupported: "the main tree's root is not a single Fallback"};
  }
  const tree = {name: main.getAttribute("ID") || "Activity", root: control.getAttribute("name") || "phases", phases: []};
  for (const seq of control.children) {
    if (!PHASE_TAGS.has(seq.tagName)) return {unsupported: `<${seq.tagName}> under the root is not a phase (a Sequence)`};
    const phase = {uid: uid(), name: seq.getAttribute("name") || `phase_${tree.phases.length + 1}`, nodes: []};
    for (const leaf of seq.children) {
      if (leaf.children.length) return {unsupported: `<${leaf.tagName}> in phase ${phase.name} has children`};
      const id = EXPLICIT_LEAVES.has(leaf.tagName) ? leaf.getAttribute("ID") || "" : leaf.tagName;
      const ports = {};
      for (const attr of leaf.attributes) {
        if (!METADATA.has(attr.name)) ports[attr.name] = attr.value;
      }
      phase.nodes.push({uid: uid(), id, name: leaf.getAttribute("name") || id, ports});
    }
    tree.phases.push(phase);
  }
  return {tree};
}

/** Put every phase's Conditions before its SCANs (keeping their order): rule 4. */
export function normalise(palette, tree) {
  for (const phase of tree.phases) phase.nodes = ordered(palette, phase);
  return tree;
}

const escape = (s) => String(s).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;").replace(/"/g, "&quot;");

/** The nodes of a phase in the order they are written: Conditions, then SCANs. */
export function ordered(palette, phase) {
  const conds = phase.nodes.filter((n) => kindOf(palette, n.id) === "Condition");
  const rest = phase.nodes.filter((n) => kindOf(palette, n.id) !== "Condition");
  return [...conds, ...rest];
}

/**
 * The tree as BT.CPP v4 XML with ``modelXml`` (the TreeNodesModel) and where everything is:
 * {xml, lines: Map(line → {kind: "root"|"phase"|"node"|"tree", uid})}.
 */
export function serialize(tree, palette, modelXml = "") {
  const out = ['<?xml version="1.0" encoding="UTF-8"?>'];
  const lines = new Map();
  const at = (what) => lines.set(out.length + 1, what); // the line the next push writes
  at({kind: "tree"});
  out.push(`<root BTCPP_format="4" main_tree_to_execute="${escape(tree.name)}">`);
  at({kind: "tree"});
  out.push(`  <BehaviorTree ID="${escape(tree.name)}">`);
  at({kind: "root"});
  out.push(`    <Fallback name="${escape(tree.root)}">`);
  for (const phase of tree.phases) {
    at({kind: "phase", uid: phase.uid});
    out.push(`      <Sequence name="${escape(phase.name)}">`);
    for (const node of ordered(palette, phase)) {
      const attrs = [`name="${escape(node.name)}"`];
      for (const [key, value] of Object.entries(node.ports)) attrs.push(`${key}="${escape(value)}"`);
      at({kind: "node", uid: node.uid});
      out.push(`        <${node.id || "Unknown"} ${attrs.join(" ")}/>`);
    }
    out.push("      </Sequence>");
  }
  out.push("    </Fallback>", "  </BehaviorTree>");
  const model = modelFor(modelXml, new Set(tree.phases.flatMap((p) => p.nodes.map((n) => n.id))));
  if (model) out.push(...model.replace(/\s+$/, "").split("\n").map((l) => (l.startsWith("  ") ? l : `  ${l}`)));
  out.push("</root>", "");
  return {xml: out.join("\n"), lines};
}

/**
 * The palette's ``TreeNodesModel`` (``modelXml``) cut down to the node types in ``ids``: a
 * file carries the models of the nodes it uses, not the whole palette. "" when none is used.
 */
export function modelFor(modelXml, ids) {
  if (!modelXml || !ids.size) return "";
  const doc = new DOMParser().parseFromString(modelXml, "application/xml");
  const root = doc.documentElement;
  if (!root || root.tagName !== "TreeNodesModel") return "";
  for (const decl of [...root.children]) {
    if (ids.has(decl.getAttribute("ID"))) continue;
    const before = decl.previousSibling;
    if (before && before.nodeType === Node.TEXT_NODE && !before.textContent.trim()) before.remove();
    decl.remove();
  }
  if (!root.children.length) return "";
  return new XMLSerializer().serializeToString(root);
}

// --- finding and naming ---------------------------------------------------------------------

export function findPhase(tree, phaseUid) {
  const index = tree.phases.findIndex((p) => p.uid === phaseUid);
  return index < 0 ? null : {phase: tree.phases[index], index};
}

export function findNode(tree, nodeUid) {
  for (const phase of tree.phases) {
    const index = phase.nodes.findIndex((n) => n.uid === nodeUid);
    if (index >= 0) return {phase, node: phase.nodes[index], index};
  }
  return null;
}

const snake = (id) => id.replace(/([a-z0-9])([A-Z])/g, "$1_$2").toLowerCase();

function taken(tree) {
  const names = new Set();
  for (const p of tree.phases) {
    names.add(p.name);
    for (const n of p.nodes) names.add(n.name);
  }
  return names;
}

/** ``base_N``, the first N not used by any phase or node of the tree. */
export function uniqueName(tree, base) {
  const names = taken(tree);
  for (let k = 1; ; k++) {
    const name = `${base}_${k}`;
    if (!names.has(name)) return name;
  }
}

// Comparisons a new Condition starts with, by node type: a threshold a person would try first.
const FIRST_OP = {Distance: "le", Tilt: "gt", PathProgress: "ge", Clearance: "lt", Height: "gt"};
const FIRST_VALUE = {Tilt: "30", PathProgress: "0.5", Clearance: "0.05", Height: "0.05"};

const round2 = (x) => (Math.round(x * 20) / 20).toFixed(2);

/**
 * Values for the required ports of a new node of palette type ``type`` in ``scene`` (the
 * scenes API's entry): the held object for ``object`` and ``a``, the goal (or the first other
 * object) for ``target``, ``b`` and ``above``, an obstacle for ``obstacle``, the owner's
 * centre (or first keypoint), the scene's first path, every goal as candidates, ``{goal}``
 * for an output, and a first comparison (``Distance``: within half the start distance).
 * Optional ports are left to their declared defaults.
 */
export function defaultPorts(type, scene) {
  const ports = {};
  if (!type) return ports;
  const objects = (scene?.objects || []).filter((o) => o.name !== "ee");
  const held = scene?.grasped || objects[0]?.name || "";
  const others = objects.map((o) => o.name).filter((n) => n !== held);
  const goal = scene?.goals?.[0] || others[0] || "";
  const obstacle = (scene?.obstacles || []).find((n) => n !== held && !(scene?.goals || []).includes(n) && n !== goal)
    || (scene?.obstacles || []).find((n) => n !== held) || goal;
  const pick = (name) => ({object: held, a: held, target: goal, b: goal, above: goal, obstacle}[name] ?? goal);
  for (const port of type.ports) {
    if (!port.required) continue;
    let value = "";
    switch (port.kind) {
      case "object": value = pick(port.name); break;
      case "objects": value = (scene?.goals?.length ? scene.goals : others).join(","); break;
      case "keypoint": {
        const owner = objects.find((o) => o.name === ports[port.keypoint_of]);
        const kps = owner ? owner.keypoints : [];
        value = kps.includes("centre") ? "centre" : kps[0] || "";
        break;
      }
      case "path": value = scene?.paths?.[0] || ""; break;
      case "blackboard": value = "{goal}"; break;
      case "enum": value = port.name === "op" ? FIRST_OP[type.id] || port.choices[0] : port.choices[0]; break;
      case "float":
      case "int":
        if (type.id === "Distance" && port.name === "value") {
          const a = objects.find((o) => o.name === ports.a);
          const b = objects.find((o) => o.name === ports.b);
          const d = a?.position && b?.position ? Math.hypot(...a.position.map((x, i) => x - b.position[i])) : 0.6;
          value = round2(Math.max(0.05, d / 2));
        } else {
          value = FIRST_VALUE[type.id] ?? String(Number.isFinite(port.low) ? port.low : 0);
        }
        break;
      default: value = "";
    }
    if (value !== "") ports[port.name] = value;
  }
  return ports;
}

/** A new node of type ``id`` with a fresh name and its required ports filled with
 * :func:`defaultPorts` from the palette and the scene (none without them). */
export function newNode(tree, id, palette = null, scene = null) {
  const ports = palette ? defaultPorts(typeOf(palette, id), scene) : {};
  return {uid: uid(), id, name: uniqueName(tree, snake(id)), ports};
}

// --- edits (each changes ``tree`` in place) --------------------------------------------------

/**
 * Put ``node`` into ``phase`` before the node ``beforeUid`` (null: at the end of its kind's
 * lane). A Condition never lands after a SCAN, nor a SCAN before a Condition.
 */
export function insertNode(palette, phase, node, beforeUid = null) {
  const nodes = phase.nodes;
  const conditions = nodes.filter((n) => kindOf(palette, n.id) === "Condition").length;
  const [low, high] = kindOf(palette, node.id) === "Condition" ? [0, conditions] : [conditions, nodes.length];
  const at = beforeUid ? nodes.findIndex((n) => n.uid === beforeUid) : -1;
  const index = at < 0 ? high : Math.min(high, Math.max(low, at));
  nodes.splice(index, 0, node);
}

export function removeNode(tree, nodeUid) {
  const found = findNode(tree, nodeUid);
  if (found) found.phase.nodes.splice(found.index, 1);
  return found;
}

export function moveNode(palette, tree, nodeUid, toPhaseUid, beforeUid = null) {
  if (nodeUid === beforeUid) return;
  const found = removeNode(tree, nodeUid);
  const target = findPhase(tree, toPhaseUid);
  if (found && target) insertNode(palette, target.phase, found.node, beforeUid);
}

export function duplicateNode(palette, tree, nodeUid) {
  const found = findNode(tree, nodeUid);
  if (!found) return null;
  const copy = {...structuredClone(found.node), uid: uid(), name: uniqueName(tree, found.node.name)};
  const next = found.phase.nodes[found.index + 1];
  insertNode(palette, found.phase, copy, next ? next.uid : null);
  return copy;
}

export function addPhase(tree, index = tree.phases.length, nodes = []) {
  const phase = {uid: uid(), name: uniqueName(tree, "phase"), nodes};
  tree.phases.splice(index, 0, phase);
  return phase;
}

export function movePhase(tree, phaseUid, beforeUid = null) {
  if (phaseUid === beforeUid) return;
  const found = findPhase(tree, phaseUid);
  if (!found) return;
  tree.phases.splice(found.index, 1);
  const index = beforeUid ? tree.phases.findIndex((p) => p.uid === beforeUid) : -1;
  tree.phases.splice(index < 0 ? tree.phases.length : index, 0, found.phase);
}

export function removePhase(tree, phaseUid) {
  const found = findPhase(tree, phaseUid);
  if (found) tree.phases.splice(found.index, 1);
}

export function duplicatePhase(tree, phaseUid) {
  const found = findPhase(tree, phaseUid);
  if (!found) return null;
  const copy = structuredClone(found.phase);
  copy.uid = uid();
  copy.name = uniqueName(tree, found.phase.name);
  for (const n of copy.nodes) {
    n.uid = uid();
    n.name = uniqueName({phases: [...tree.phases, copy]}, n.name);
  }
  tree.phases.splice(found.index + 1, 0, copy);
  return copy;
}
