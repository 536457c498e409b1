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
    expect(page.locator('.node[data-name="far_from_cup"] .ports')).not_to_contain_text("value")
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
