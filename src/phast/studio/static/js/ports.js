// Port forms, generated from the port declarations of the palette (docs/design.md §5):
// one field per port, of the port's kind, that refuses a value the checker would refuse.

import {h} from "./dom.js";

const NUMBER = /^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/;
const INTEGER = /^[+-]?\d+$/;

/** The comparison operators as symbols (the file writes lt, le, gt, ge). */
export const OP_SYMBOL = {lt: "<", le: "≤", gt: ">", ge: "≥"};
const OP_WORDS = {lt: "less than", le: "at most", gt: "more than", ge: "at least"};

/** A choice as the form shows it: ``≤  at most`` for ``le``; other choices as written. */
export const choiceLabel = (port, c) => (port.kind === "enum" && OP_SYMBOL[c] ? `${OP_SYMBOL[c]}  ${OP_WORDS[c]}` : c);

/** The port's range in words, as the palette says it ("[0, 100] m", "one of lt, le"). */
export const rangeText = (port) => port.range || "";

/**
 * Check the text of a port: {ok, value, error}. ``value`` null means "not written": the
 * port takes its default (only for a port that has one).
 */
export function validate(port, text, names = null) {
  const raw = String(text ?? "").trim();
  if (raw === "") {
    return port.required ? {ok: false, error: `${port.name} is required`} : {ok: true, value: null};
  }
  switch (port.kind) {
    case "enum":
      return port.choices.includes(raw)
        ? {ok: true, value: raw}
        : {ok: false, error: `${port.name} is one of ${port.choices.map((c) => OP_SYMBOL[c] || c).join(", ")}`};
    case "float":
    case "int": {
      const pattern = port.kind === "int" ? INTEGER : NUMBER;
      const value = Number(raw);
      if (!pattern.test(raw) || !Number.isFinite(value)) {
        return {ok: false, error: `${port.name} must be ${port.kind === "int" ? "a whole number" : "a number"}${port.unit ? ` in ${port.unit}` : ""}`};
      }
      const low = port.low ?? -Infinity;
      const high = port.high ?? Infinity;
      const tooLow = port.low_open ? value <= low : value < low;
      const tooHigh = port.high_open ? value >= high : value > high;
      if (tooLow || tooHigh) return {ok: false, error: `${port.name} must lie in ${rangeText(port)}`};
      return {ok: true, value: raw};
    }
    case "object":
    case "keypoint":
      if (names && !names.includes(raw)) {
        return {ok: false, error: `${raw} is not ${port.kind === "object" ? "an object" : "a keypoint"} of the scene (${names.join(", ") || "none"})`};
      }
      return {ok: true, value: raw};
    default:
      return {ok: true, value: raw};
  }
}

function choicesFor(port, ports, scene) {
  if (port.kind === "enum") return port.choices;
  if (!scene) return null;
  if (port.kind === "object") return scene.objects.map((o) => o.name);
  if (port.kind === "keypoint") {
    const owner = scene.objects.find((o) => o.name === ports[port.keypoint_of]);
    return owner ? owner.keypoints : [];
  }
  return null;
}

/**
 * A form field for ``port`` of a node whose port texts are ``ports``: calls ``onChange(value)``
 * with a valid value (null: the default) and refuses invalid ones, saying why.
 */
export function portField(port, ports, scene, onChange) {
  const value = ports[port.name] ?? "";
  const id = `port-${port.name}`;
  const error = h("div", {class: "error", role: "alert"});
  const choices = choicesFor(port, ports, scene);
  let input;
  if (choices) {
    const opts = [["", port.required ? "choose…" : `default (${choiceLabel(port, port.default)})`], ...choices.map((c) => [c, choiceLabel(port, c)])];
    if (value && !choices.includes(value)) opts.push([value, `${value} (not in the scene)`]);
    input = h("select", {id, name: port.name}, ...opts.map(([v, label]) => h("option", {value: v}, label)));
    input.value = value;
  } else {
    input = h("input", {id, name: port.name, value, spellcheck: "false", autocomplete: "off",
      inputmode: port.kind === "float" || port.kind === "int" ? "decimal" : null,
      placeholder: port.required ? "required" : `default ${port.default}`});
  }
  const apply = () => {
    const result = validate(port, input.value, choices && port.kind !== "enum" ? choices : null);
    input.classList.toggle("invalid", !result.ok);
    input.setAttribute("aria-invalid", String(!result.ok));
    error.textContent = result.ok ? "" : result.error;
    if (result.ok) onChange(result.value);
  };
  input.addEventListener(choices ? "change" : "input", apply);
  if (value !== "") {
    const first = validate(port, value, choices && port.kind !== "enum" ? choices : null);
    if (!first.ok) {
      input.classList.add("invalid");
      error.textContent = first.error;
    }
  }
  const unit = port.unit ? h("span", {class: "unit"}, ` (${port.unit})`) : null;
  const help = [port.description, rangeText(port) && port.kind !== "enum" ? `range ${rangeText(port)}` : "",
    port.required ? "" : `default ${port.default}`].filter(Boolean).join(" · ");
  return h("div", {class: "port", "data-port": port.name},
    h("label", {for: id}, port.name, unit, port.required ? h("span", {class: "req"}, " *") : null),
    input, h("div", {class: "help"}, help), error);
}
