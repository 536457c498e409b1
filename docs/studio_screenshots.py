"""Make the studio's screenshots in docs/: the editor with the paper's tree open and the run
view of a MuJoCo run while it pours.

    python docs/studio_screenshots.py            # needs Debian's chromium
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[1]
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


def main() -> int:
    ws = Path(tempfile.mkdtemp(prefix="phast-studio-shots-"))
    for name in ("pour.xml", "pour_paper.xml"):
        shutil.copy(ROOT / "activities" / name, ws / name)
    server = subprocess.Popen([sys.executable, "-m", "phast", "studio", "--workspace", str(ws),
                               "--port", "0", "--no-browser"], stdout=subprocess.PIPE, text=True)
    try:
        assert server.stdout is not None
        url = re.sub(r"^studio: ", "", server.stdout.readline().strip())
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
            page = browser.new_page(viewport={"width": 1600, "height": 940})
            page.goto(url)
            page.wait_for_selector("body[data-ready=true]")
            page.select_option("#open-select", "pour_paper.xml")
            page.wait_for_selector(".tree-root[data-findings~=coverage-gap]")
            page.click('.node[data-name="rotate_about_neck"]')
            page.wait_for_selector("#phase-map:not([hidden])")
            page.wait_for_timeout(800)
            page.screenshot(path=str(ROOT / "docs" / "studio-editor.png"))
            page.click("#tab-run")
            page.select_option("#run-tree", "pour.xml")
            page.select_option("#run-sim", "mujoco")
            page.select_option("#run-operator", "joystick")
            page.click("#run-start")
            page.wait_for_selector('#phase-history li[data-phase="pour"]', timeout=120000)
            page.wait_for_timeout(2500)  # the stream of liquid is well under way
            page.screenshot(path=str(ROOT / "docs" / "studio-run.png"))
            page.wait_for_selector("#run-end[data-report=ready]", timeout=120000)
            browser.close()
    finally:
        server.terminate()
        server.wait(15)
        shutil.rmtree(ws, ignore_errors=True)
    print("wrote docs/studio-editor.png and docs/studio-run.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
