// Small DOM helpers: build elements without a framework.

/**
 * Make an element: h("div", {class: "x", onclick: f, "data-uid": "3"}, "text", child).
 * Attributes whose value is null, undefined or false are left out; true sets an empty one.
 */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === null || value === undefined || value === false) continue;
    if (key.startsWith("on") && typeof value === "function") {
      el.addEventListener(key.slice(2), value);
    } else if (key === "class") {
      el.className = value;
    } else if (key === "style") {
      el.style.cssText = value; // through the CSSOM: the page's CSP allows no style attributes
    } else if (key === "text") {
      el.textContent = value;
    } else {
      el.setAttribute(key, value === true ? "" : String(value));
    }
  }
  for (const child of children.flat()) {
    if (child === null || child === undefined || child === false) continue;
    el.append(child instanceof Node ? child : String(child));
  }
  return el;
}

export const $ = (selector, root = document) => root.querySelector(selector);

/** Replace the options of a <select>, keeping its value when it is still there. */
export function setOptions(select, options, keep = true) {
  const old = select.value;
  select.replaceChildren(...options.map(([value, label]) => h("option", {value}, label)));
  if (keep && options.some(([value]) => value === old)) select.value = old;
}

/** Text with ``literal`` and *emphasis* spans (docstrings use them) as code and emphasis. */
export function richText(text) {
  const parts = String(text).split(/``([^`]+)``/);
  return parts.flatMap((part, i) => (i % 2 ? [h("code", {}, part)]
    : part.split(/\*([^*]+)\*/).map((p, k) => (k % 2 ? h("em", {}, p) : p))));
}
