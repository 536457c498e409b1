"""PHAST Studio in a real browser: Playwright drives Debian's chromium, headless, against
``phast studio`` (docs/design.md §13). ``.ci/run`` installs chromium."""

from __future__ import annotations

import http.server
import re
import shutil
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser, Page, expect, sync_playwright

from phast.formats.btcpp import read_tree
from studio_live import LiveStudio, live_studio

pytestmark = [pytest.mark.browser, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    assert Path(CHROMIUM).exists(), "install Debian's chromium (.ci/run does)"
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture
def studio(tmp_path: Path) -> Iterator[LiveStudio]:
    ws = tmp_path / "ws"
    ws.mkdir()
    for name in ("pour.xml", "pour_paper.xml"):
        shutil.copy(ROOT / "activities" / name, ws / name)
    with live_studio(ws) as s:
        yield s


@pytest.fixture
def page(browser: Browser, studio: LiveStudio) -> Iterator[Page]:
    context = browser.new_context(viewport={"width": 1500, "height": 1000})
    p = context.new_page()
    errors: list[str] = []
    p.on("pageerror", lambda e: errors.append(str(e)))
    p.goto(studio.url)
    expect(p.locator("body")).to_have_attribute("data-ready", "true", timeout=20000)
    yield p
    context.close()
    assert errors == []


# --- the editor ----------------------------------------------------------------------------

def drag(page: Page, node_id: str, target: str) -> None:
    card = f'.palette-card[data-id="{node_id}"]'
    page.locator(card).scroll_into_view_if_needed()
    page.drag_and_drop(card, target)


def phase(name: str) -> str:
    return f'.phase[data-name="{name}"]'


def set_ports(page: Page, name: str, **ports: str) -> None:
    """Fill the inspector of the node just dropped: its name, then its ports."""
    page.fill("#field-name", name)
    for port, value in ports.items():
        field = page.locator(f"#port-{port}")
        if field.evaluate("el => el.tagName") == "SELECT":
            field.select_option(value)
        else:
            field.fill(value)
        expect(field).not_to_have_class(re.compile(r"\binvalid\b"))


def rename_phase(page: Page, old: str, new: str) -> None:
    page.click(f"{phase(old)} .phase-head .name")
    page.fill("#field-phase-name", new)
    expect(page.locator(phase(new))).to_have_count(1)


def structure(path: Path) -> list[tuple[str, list[tuple[str, str, dict]]]]:
    tree = read_tree(path)
    return [(p.name, [(n.ID, n.name, dict(n.params)) for n in (*p.conditions, *p.scans)])
            for p in tree.phases]


def test_build_the_corrected_pouring_tree_from_empty_and_save_it(page: Page, studio: LiveStudio):
    page.select_option("#template-select", "empty")
    expect(page.locator(".phase")).to_have_count(0)
    page.click(".tree-root")
    page.fill("#field-tree-ID", "Pour")
    page.fill("#field-root-Fallback-name", "pour_activity")

    # free motion: a Condition dropped below the phases makes the first phase
    drag(page, "Distance", ".new-phase")
    set_ports(page, "far_from_cup", a="bottle", b="cup", op="gt")
    value = page.locator("#port-value")
    value.fill("-1")  # refused: out of [0, 100] m
    expect(value).to_have_class(re.compile(r"\binvalid\b"))
    expect(page.locator('.port[data-port="value"] .error')).to_contain_text("[0, 100]")
    expect(page.locator('.node[data-name="far_from_cup"] .ports')).not_to_contain_text("-1")
    value.fill("0.30")
    drag(page, "Direct", f"{phase('phase_1')} .lane.scans")
    set_ports(page, "move_freely", object="bottle", speed="0.10")
    rename_phase(page, "phase_1", "free_motion")

    # pour: tilted, tip about the centre (the keypoint menu follows the object chosen)
    drag(page, "Tilt", ".new-phase")
    set_ports(page, "tilted", object="bottle", op="gt", value="5")
    drag(page, "RotateAbout", f"{phase('phase_1')} .lane.scans")
    set_ports(page, "pour_about_centre", object="bottle", point="centre", target="cup")
    rename_phase(page, "phase_1", "pour")

    # tip, made first by duplicating pour and deleting its condition ...
    page.click(f'{phase("pour")} button[aria-label="duplicate pour"]')
    rename_phase(page, "pour_1", "tip")
    page.click(f'{phase("tip")} .node[data-id="Tilt"] button[title="delete"]')
    page.click(f'{phase("tip")} .node[data-id="RotateAbout"]')
    page.fill("#field-name", "tip_about_centre")

    # ... then approach, dragged above tip: phases are in priority order
    drag(page, "ProjectToLine", ".new-phase")
    set_ports(page, "project_to_cup", object="bottle", target="cup")
    drag(page, "Distance", f"{phase('phase_1')} .lane.conditions")
    set_ports(page, "not_close", a="bottle", b="cup", op="ge", value="0.15")
    rename_phase(page, "phase_1", "approach")
    names = page.locator(".phase .phase-head .name")
    expect(names).to_have_text(["free_motion", "pour", "tip", "approach"])
    page.drag_and_drop(f"{phase('approach')} .phase-head", f"{phase('tip')} .phase-head")
    expect(names).to_have_text(["free_motion", "pour", "approach", "tip"])

    # undo and redo the reordering
    page.click("#undo")
    expect(names).to_have_text(["free_motion", "pour", "tip", "approach"])
    page.click("#redo")
    expect(names).to_have_text(["free_motion", "pour", "approach", "tip"])

    expect(page.locator("#check-summary")).to_have_text("valid: 4 phases, no findings", timeout=10000)
    expect(page.locator("#phase-map")).to_be_visible(timeout=15000)
    page.fill("#save-path", "built/pour.xml")
    page.click("#save-as")
    expect(page.locator("#status")).to_have_text("saved built/pour.xml")

    saved = studio.workspace / "built" / "pour.xml"
    check = subprocess.run([sys.executable, "-m", "phast", "check", str(saved)],
                           capture_output=True, text=True)
    assert check.returncode == 0, check.stdout + check.stderr
    assert structure(saved) == structure(ROOT / "activities" / "pour.xml")
    assert read_tree(saved).name == "Pour"
    # the file carries the models of the node types it uses, not the whole palette's
    modelled = set(re.findall(r'<(?:Condition|Action) ID="(\w+)"', saved.read_text()))
    assert modelled == {"Distance", "Tilt", "Direct", "RotateAbout", "ProjectToLine"}


def test_the_paper_tree_s_coverage_gap_is_shown_on_its_root(page: Page):
    page.select_option("#open-select", "pour_paper.xml")
    root = page.locator(".tree-root")
    expect(root).to_have_attribute("data-findings", "coverage-gap", timeout=10000)
    expect(root.locator(".finding.warning")).to_contain_text("no phase is active")
    neck = page.locator('.node[data-name="rotate_about_neck"]')
    expect(neck).to_have_attribute("data-findings", "out-of-reach")
    for other in page.locator(".phase, .node").all():
        assert "coverage-gap" not in (other.get_attribute("data-findings") or "")
    expect(page.locator('#diagnostics li[data-rule="coverage-gap"]')).to_contain_text("pour:")
    # reorder two conditions of a phase by dragging one onto the other, then undo it
    conditions = page.locator(f'{phase("translate")} .lane.conditions .node')
    expect(conditions).to_have_count(2)
    assert [c.get_attribute("data-name") for c in conditions.all()] == ["near_cup",
                                                                         "not_too_close"]
    page.drag_and_drop(f'{phase("translate")} .node[data-name="not_too_close"]',
                       f'{phase("translate")} .node[data-name="near_cup"]')
    expect(conditions.first).to_have_attribute("data-name", "not_too_close")
    expect(page.locator("#file-name")).to_have_class(re.compile("dirty"))
    page.keyboard.press("Control+z")
    expect(conditions.first).to_have_attribute("data-name", "near_cup")


# --- the run view --------------------------------------------------------------------------

def start_run(page: Page, tree: str, operator: str, sim: str = "kinematic") -> None:
    page.click("#tab-run")
    page.select_option("#run-tree", tree)
    page.select_option("#run-sim", sim)
    page.select_option("#run-operator", operator)
    page.click("#run-start")


def test_a_kinematic_run_with_the_joystick_pours_and_ends_with_the_report(page: Page):
    start_run(page, "pour.xml", "joystick")
    history = page.locator("#phase-history li")
    expect(history.first).to_have_attribute("data-phase", "free_motion", timeout=20000)
    page.click("#run-pause")
    expect(page.locator("#run-state")).to_have_attribute("data-state", "paused")
    page.wait_for_timeout(300)
    _, k1 = readout(page)
    page.wait_for_timeout(700)
    assert readout(page)[1] == k1  # paused: no tick
    page.click("#run-pause")  # now "Resume"
    expect(page.locator("#run-state")).to_have_attribute("data-state", "running")
    expect(page.locator('#phase-history li[data-phase="pour"]')).to_have_count(1, timeout=60000)
    expect(page.locator("#run-end")).to_have_attribute("data-report", "ready", timeout=60000)
    expect(page.locator("#run-verdict")).to_contain_text("Success: target reached")
    report = page.frame_locator("#report")
    expect(report.locator("h1")).to_contain_text("succeeded")
    lit = page.locator('.run-node.st-1[data-kind="phase"]')
    expect(lit).to_have_count(1)
    print(f"frames received: {page.locator('#run-state').get_attribute('data-fps')} per second")


READOUT_ABOVE = "([key, v]) => Number(document.querySelector('#readout').dataset[key]) > v"
READOUT_BELOW = "([key, v]) => Number(document.querySelector('#readout').dataset[key]) < v"


def readout(page: Page) -> tuple[float, int]:
    data = page.locator("#readout")
    return float(data.get_attribute("data-x") or "nan"), int(data.get_attribute("data-k") or -1)


def test_you_drive_the_bottle_with_the_keyboard_and_releasing_holds(page: Page):
    start_run(page, "pour.xml", "browser")
    expect(page.locator("#you-help")).to_be_visible()
    expect(page.locator("#run-state")).to_have_attribute("data-state", "running", timeout=20000)
    page.wait_for_function(READOUT_ABOVE, arg=["k", 10])
    page.click("#scene3d")
    x0, _ = readout(page)
    page.keyboard.down("w")
    page.wait_for_function(READOUT_ABOVE, arg=["x", x0 + 0.03], timeout=10000)
    page.keyboard.up("w")
    page.wait_for_timeout(600)
    x1, k1 = readout(page)
    page.wait_for_timeout(1000)
    x2, k2 = readout(page)
    assert x1 > x0 + 0.03
    assert k2 > k1 and x2 == x1  # frames keep coming; the bottle holds
    page.keyboard.down("s")
    page.wait_for_function(READOUT_BELOW, arg=["x", x2 - 0.01], timeout=10000)
    page.keyboard.up("s")
    page.click("#run-stop")
    expect(page.locator("#run-verdict")).to_have_text(
        re.compile(r"^Stopped: stopped by the user after \d+\.\d s"), timeout=20000)
    expect(page.locator("#run-end")).to_have_attribute("data-stopped", "true")
    expect(page.locator("#run-verdict")).not_to_contain_text("failed")
    page.click("#run-reset")
    expect(page.locator("#run-state")).to_have_attribute("data-state", "none")
    expect(page.locator("#run-start")).to_be_enabled()
    expect(page.locator("#run-end")).to_be_hidden()


# --- security ------------------------------------------------------------------------------

class _OtherSite(http.server.BaseHTTPRequestHandler):
    def do_GET(self) -> None:
        body = b"<!doctype html><title>another site</title>"
        self.send_response(200)
        self.send_header("content-type", "text/html")
        self.send_header("content-length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args: object) -> None:
        pass


SOCKET_JS = """async (url) => await new Promise((done) => {
  const ws = new WebSocket(url);
  ws.onopen = () => { done("open"); ws.close(); };
  ws.onerror = () => done("refused");
})"""


def test_security_token_origin_workspace_and_body_limit(browser: Browser, studio: LiveStudio,
                                                         page: Page):
    stranger = browser.new_context()
    try:
        p = stranger.new_page()
        assert p.goto(f"{studio.base}/api/palette").status == 401
        assert p.goto(f"{studio.base}/").status == 401
        other = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _OtherSite)
        threading.Thread(target=other.serve_forever, daemon=True).start()
        try:
            p.goto(f"http://127.0.0.1:{other.server_address[1]}/")
            run_id = page.evaluate("""async () => (await (await fetch('/api/runs', {method: 'POST',
                headers: {'content-type': 'application/json'},
                body: JSON.stringify({tree: 'pour.xml', operator: 'ideal', duration: 30})})).json()).id""")
            ws_url = f"ws://127.0.0.1:{studio.port}/api/runs/{run_id}?token={studio.token}"
            assert p.evaluate(SOCKET_JS, ws_url) == "refused"
        finally:
            other.shutdown()
        # the studio's own page, with the same token, is let in
        assert page.evaluate(SOCKET_JS, f"ws://127.0.0.1:{studio.port}/api/runs/{run_id}") == "open"
    finally:
        stranger.close()
    before = sorted(str(q) for q in studio.workspace.parent.rglob("*"))
    status = page.evaluate("""async () => (await fetch('/api/trees/..%2Fx.xml', {method: 'PUT',
        headers: {'content-type': 'application/json'}, body: JSON.stringify({xml: '<root/>'})})).status""")
    assert status == 400
    assert sorted(str(q) for q in studio.workspace.parent.rglob("*")) == before
    status = page.evaluate("""async () => (await fetch('/api/check', {method: 'POST',
        headers: {'content-type': 'application/json'},
        body: JSON.stringify({xml: 'x'.repeat(3 * 1024 * 1024)})})).status""")
    assert status == 413


# --- the palette comes from the registry; the Gamepad API -------------------------------------

@pytest.fixture
def lifted_studio(tmp_path: Path, monkeypatch) -> Iterator[str]:
    """A studio served in this process, whose palette has a node type registered here."""
    import time

    import uvicorn

    from phast.geometry import Pose
    from phast.palette import Port, Scan
    from phast.palette.registry import PALETTE
    from phast.studio.app import StudioSettings, create_app
    from phast.studio.auth import allowed_hosts
    from phast.studio.server import address, bind
    from phast.studio.workspace import Workspace

    class Lift(Scan):
        """Move *straight up* with the input's ``z``."""

        ID = "Lift"
        PORTS = (Port("object", "object", "the controlled object"),
                 Port("speed", "float", "speed at full input", unit="m/s", default=0.05,
                      low=0, high=1))

        def compile(self, world):
            self._object(world)
            k = self.params["speed"]
            return lambda pose, u, dt: Pose((pose.position[0], pose.position[1],
                                             pose.position[2] + k * dt * u[2]), pose.quat)

    monkeypatch.setattr(PALETTE, "_types", {**PALETTE._types, "Lift": Lift})
    sock = bind("127.0.0.1", 0)
    port = sock.getsockname()[1]
    app = create_app(StudioSettings(Workspace(tmp_path), "tok", port, allowed_hosts("127.0.0.1"),
                                    tmp_path / "reports"))
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", lifespan="on"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    while not server.started:
        time.sleep(0.01)
    yield address("127.0.0.1", port, "tok")
    server.should_exit = True
    thread.join(15)


def test_a_node_type_registered_in_python_is_in_the_palette_and_its_form(browser: Browser,
                                                                          lifted_studio: str):
    context = browser.new_context(viewport={"width": 1500, "height": 1000})
    try:
        p = context.new_page()
        p.goto(lifted_studio)
        expect(p.locator("body")).to_have_attribute("data-ready", "true", timeout=20000)
        card = p.locator('.palette-group[data-kind="Action"] .palette-card[data-id="Lift"]')
        expect(card).to_contain_text("straight up")
        p.select_option("#template-select", "empty")
        drag(p, "Lift", ".new-phase")
        expect(p.locator('.port[data-port="speed"] label')).to_contain_text("(m/s)")
        speed = p.locator("#port-speed")
        speed.fill("2")
        expect(p.locator('.port[data-port="speed"] .error')).to_contain_text("[0, 1] m/s")
        speed.fill("0.2")
        p.select_option("#port-object", "bottle")
        expect(p.locator("#check-summary")).to_have_text("valid: 1 phase, no findings",
                                                        timeout=10000)
    finally:
        context.close()


GAMEPAD = """() => {
  window.testPad = {id: "test pad", connected: true, axes: [0, 0, 0, 0], buttons: []};
  navigator.getGamepads = () => [window.testPad];
}"""


def test_a_gamepad_drives_the_bottle_through_the_gamepad_api(browser: Browser,
                                                             studio: LiveStudio):
    context = browser.new_context(viewport={"width": 1500, "height": 1000})
    try:
        p = context.new_page()
        p.add_init_script(f"({GAMEPAD})()")
        p.goto(studio.url)
        expect(p.locator("body")).to_have_attribute("data-ready", "true", timeout=20000)
        start_run(p, "pour.xml", "browser")
        p.wait_for_function(READOUT_ABOVE, arg=["k", 10], timeout=20000)
        x0, _ = readout(p)
        p.evaluate("() => { window.testPad.axes = [0, -1, 0, 0]; }")  # the left stick pushed
        p.wait_for_function(READOUT_ABOVE, arg=["x", x0 + 0.03], timeout=10000)
        p.evaluate("() => { window.testPad.axes = [0, 0, 0, 0]; }")
        p.wait_for_timeout(600)
        x1, k1 = readout(p)
        p.wait_for_timeout(800)
        x2, k2 = readout(p)
        assert k2 > k1 and x2 == x1 > x0 + 0.03
        p.click("#run-stop")
        expect(p.locator("#run-verdict")).to_contain_text("stopped by the user after",
                                                          timeout=20000)
    finally:
        context.close()


# --- the newcomer's path: the editor helps, the run view explains ------------------------------

MISSING_OP = """<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="T">
  <BehaviorTree ID="T">
    <Fallback name="phases">
      <Sequence name="near">
        <Distance name="close" a="bottle" b="cup" value="0.3"/>
        <Direct name="move" object="bottle"/>
      </Sequence>
    </Fallback>
  </BehaviorTree>
</root>
"""


def js(page: Page, module: str, expression: str):
    """Evaluate ``expression`` with the page's module ``module`` imported as ``m``."""
    return page.evaluate(f"async () => {{ const m = await import('/static/js/{module}'); "
                         f"return {expression}; }}")


def test_a_new_tree_starts_without_errors_and_nodes_arrive_filled_in(page: Page):
    page.select_option("#template-select", "empty")
    summary = page.locator("#check-summary")
    expect(summary).to_have_class(re.compile(r"\bempty\b"))
    expect(summary).to_contain_text("An empty tree")
    expect(page.locator("#diagnostics li")).to_have_count(0)
    # a click adds a node (a new phase: none is selected), Enter on a card adds to its phase
    page.click('.palette-card[data-id="Distance"]')
    node = page.locator('.node[data-id="Distance"]')
    expect(node).to_have_count(1)
    expect(node.locator(".ports")).to_contain_text("a=bottle b=cup ≤ value=0.35")
    page.focus('.palette-card[data-id="ProjectToLine"]')
    page.keyboard.press("Enter")
    expect(page.locator(".phase")).to_have_count(1)
    expect(page.locator('.phase .node[data-id="ProjectToLine"] .ports')).to_contain_text(
        "object=bottle target=cup")
    expect(summary).to_contain_text("valid: 1 phase", timeout=10000)
    expect(page.locator("#phase-map")).to_be_visible(timeout=15000)
    # op as symbols in the form
    page.click('.node[data-id="Distance"]')
    labels = page.locator("#port-op option").all_inner_texts()
    assert labels[1:] == ["<  less than", "≤  at most", ">  more than", "≥  at least"]
    # with errors the map stays, greyed; opened, it is shown large
    page.click('.node[data-id="ProjectToLine"] button[title="delete"]')
    expect(summary).to_contain_text("invalid", timeout=10000)
    expect(page.locator("#phase-map")).to_be_visible()
    expect(page.locator("#phase-map")).to_have_class(re.compile(r"\bstale\b"))
    expect(page.locator("#map-note")).to_contain_text("Greyed")
    page.click("#phase-map")
    expect(page.locator("#map-dialog")).to_be_visible()
    width = page.locator("#map-large").evaluate("el => el.getBoundingClientRect().width")
    assert width > 2 * page.locator("#phase-map").evaluate("el => el.getBoundingClientRect().width")
    page.click("#map-close")
    expect(page.locator("#map-dialog")).to_be_hidden()


def test_fixes_are_phrased_for_the_page_not_as_xml(page: Page, studio: LiveStudio):
    (studio.workspace / "missing_op.xml").write_text(MISSING_OP)
    page.focus("#open-select")  # the menu reads the workspace again
    expect(page.locator('#open-select option[value="missing_op.xml"]')).to_have_count(1)
    page.select_option("#open-select", "missing_op.xml")
    item = page.locator('#diagnostics li[data-rule="rule-6"]')
    expect(item).to_contain_text("missing required port 'op'", timeout=10000)
    expect(item.locator(".hint")).to_contain_text("fix: set op in the node's form")
    expect(item.locator(".hint")).not_to_contain_text('op="..."')
    assert js(page, "editor.js", "m.pageHint('add a <Sequence> per phase')") == \
        "drop a Condition or SCAN below the phases to make a phase"


def test_the_page_helpers_ramp_keys_zoom_plots_and_keep_labels_apart(page: Page):
    ramp = "{start: 0.25, seconds: 1}"
    assert js(page, "run.js", f"[m.keySpeed(0, {ramp}), m.keySpeed(0.5, {ramp}), "
              f"m.keySpeed(3, {ramp})]") == [0.25, 0.625, 1]
    assert js(page, "run.js", "m.offsetText([0.31, -0.05, -0.1])") == \
        "0.31 m forward, 0.05 m right, 0.10 m down (0.33 m away)"
    assert js(page, "run.js", "m.operatorLabel('browser:2ba509fd6af5')") == "you (keyboard or gamepad)"
    assert js(page, "run.js", "m.operatorLabel('bci')") == "bci (simulated)"
    assert js(page, "plots.js", "[m.timeSpan(1, 60), m.timeSpan(20, 60), m.timeSpan(70, 60)]") == \
        [5, 23, 70]
    tops = js(page, "plots.js", "m.spreadLabels([50, 52, 120], 0, 200)")
    assert tops[1] - tops[0] >= 13 and tops[2] == 120
    kept = js(page, "model.js", "m.modelFor('<TreeNodesModel>\\n<Condition ID=\"Tilt\"/>\\n"
              "<Action ID=\"Direct\"/>\\n</TreeNodesModel>', new Set(['Direct']))")
    assert "Direct" in kept and "Tilt" not in kept


def test_the_run_view_says_why_nothing_moves_and_where_the_cup_is(page: Page, studio: LiveStudio):
    near_only = MISSING_OP.replace('value="0.3"', 'op="le" value="0.3"').replace(
        "Direct", "ProjectToLine").replace('object="bottle"/>', 'object="bottle" target="cup"/>')
    (studio.workspace / "near_only.xml").write_text(near_only)
    page.click("#tab-run")
    page.select_option("#run-tree", "near_only.xml")
    page.select_option("#run-operator", "browser")
    expect(page.locator("#key-table")).to_contain_text("Shift + W S A D R F")
    expect(page.locator("#key-table")).to_contain_text("rotate about x, y, z instead")
    page.click("#run-start")
    hint = page.locator("#run-hint")
    expect(hint).to_have_attribute("data-kind", "no-phase", timeout=20000)
    expect(hint).to_contain_text("No phase is active")
    expect(page.locator("#run-phase")).to_have_text("none — the robot holds")
    expect(page.locator("#readout")).to_contain_text(re.compile(r"cup: .*m forward.* m away"))
    expect(page.locator(".state-legend")).to_contain_text("succeeded")
    expect(page.locator("#run-tree-view h2")).to_contain_text("you (keyboard or gamepad)")
    span = float(page.locator("#plots canvas").first.get_attribute("data-span") or "0")
    assert 0 < span < 30  # the plot spans the run so far, not the whole 60 s
    page.click("#run-stop")
    expect(page.locator("#run-end")).to_have_attribute("data-stopped", "true", timeout=20000)


TIP_ONLY = """<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="T">
  <BehaviorTree ID="T">
    <Fallback name="phases">
      <Sequence name="tip">
        <RotateAbout name="tip_it" object="bottle" point="centre" target="cup"/>
      </Sequence>
    </Fallback>
  </BehaviorTree>
</root>
"""


def test_the_run_view_says_when_the_active_phase_ignores_the_input(page: Page,
                                                                     studio: LiveStudio):
    from phast.scene import load_scene

    world = load_scene().build_world()
    back = "s" if world.get("cup").pose.position[0] > world.get("bottle").pose.position[0] else "w"
    (studio.workspace / "tip_only.xml").write_text(TIP_ONLY)
    start_run(page, "tip_only.xml", "browser")
    expect(page.locator("#run-state")).to_have_attribute("data-state", "running", timeout=20000)
    page.click("#scene3d")
    page.keyboard.down(back)  # upright already: pulling back does nothing in this phase
    hint = page.locator("#run-hint")
    expect(hint).to_have_attribute("data-kind", "ignored", timeout=10000)
    expect(hint).to_contain_text("Phase tip does not move the bottle for this input")
    expect(hint).to_contain_text("pull back to right it; it stops at upright")
    page.keyboard.up(back)
    page.keyboard.press("q")  # Q stops, as in phast teleop
    expect(page.locator("#run-verdict")).to_contain_text("stopped by the user after",
                                                         timeout=20000)


@pytest.mark.mujoco
def test_the_mujoco_arm_is_drawn_from_the_jaco_meshes(page: Page):
    start_run(page, "pour.xml", "joystick", sim="mujoco")
    expect(page.locator("#scene3d")).to_have_attribute("data-arm", "meshes", timeout=60000)
    page.click("#run-stop")
    expect(page.locator("#run-end")).to_have_attribute("data-stopped", "true", timeout=60000)
