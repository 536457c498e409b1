// PHAST Studio's page: loads what the server describes (the palette, the scenes, the
// simulations and operators) and wires the editor and the run view together.

import {api} from "./api.js";
import {$, setOptions} from "./dom.js";
import {Editor, fillMenus} from "./editor.js";
import {RunView} from "./run.js";

function setStatus(text, error = false) {
  const el = $("#status");
  el.textContent = text;
  el.classList.toggle("error", error);
}

function showView(name) {
  for (const tab of document.querySelectorAll(".tabs button")) {
    const on = tab.dataset.view === name;
    tab.setAttribute("aria-selected", String(on));
    $(`#view-${tab.dataset.view}`).hidden = !on;
  }
}

async function boot() {
  const [palette, model, options, scenes] = await Promise.all([api.palette(), api.model(), api.options(), api.scenes()]);
  const sceneSelect = $("#scene-select");
  const usable = scenes.filter((s) => !s.error);
  setOptions(sceneSelect, usable.map((s) => [s.path, s.path === "default" ? `default (${s.name})` : s.path]));
  const scene = () => usable.find((s) => s.path === sceneSelect.value) || usable[0];

  const editor = new Editor({
    palette, modelXml: model.xml, colours: options.phase_colours, scene, onStatus: setStatus,
    onSaved: async (path) => {
      await refreshOpen();
      await runs.refreshTrees(path);
    },
  });
  const runs = new RunView({
    options, scene, onStatus: setStatus,
    editorTree: () => ({path: editor.path, xml: editor.xml().xml}),
  });
  const menus = {
    onOpen: (path) => editor.open(path),
    onTemplate: (xml, title) => {
      editor.loadXml(xml, "");
      setStatus(`new tree: ${title}`);
    },
  };
  const refreshOpen = await fillMenus(scene().path, menus);
  sceneSelect.addEventListener("change", async () => {
    await fillMenus(scene().path, menus);
    editor.renderInspector();
    editor.checkNow();
  });
  for (const tab of document.querySelectorAll(".tabs button")) {
    tab.addEventListener("click", async () => {
      showView(tab.dataset.view);
      if (tab.dataset.view === "run") await runs.refreshTrees();
    });
  }
  await runs.refreshTrees();
  editor.checkNow();
  setStatus(`ready: ${palette.length} node types, ${options.sims.length} simulations`);
  document.body.dataset.ready = "true";
  window.phastStudio = {editor, runs};
}

boot().catch((err) => setStatus(`the studio could not start: ${err.message}`, true));
