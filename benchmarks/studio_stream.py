"""What the studio's run view receives, and what streaming costs the server.

    python benchmarks/studio_stream.py                  # a MuJoCo run, the joystick preset
    python benchmarks/studio_stream.py --sim kinematic --json

Starts ``phast studio`` (a subprocess, ``--port 0``), opens the page in Debian's chromium
(headless, through Playwright), starts a run of ``activities/pour.xml`` and lets it go to its
end. Reported: the frames the page received per second of wall time, the longest gap between
two frames, the trial's own pacing (missed deadlines, the largest lateness), and the server's
CPU share while the run streams (user + system time of the server process over wall time,
in % of one core; the machine's core count is reported beside it). The target for the run
view is at least 20 frames a second.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[1]
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
TICKS_PER_S = os.sysconf("SC_CLK_TCK")


def cpu_s(pid: int) -> float:
    """User + system CPU time of a process so far (s)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS_PER_S


def measure(sim: str, operator: str, chromium: str) -> dict[str, object]:
    ws = Path(tempfile.mkdtemp(prefix="phast-studio-bench-"))
    shutil.copy(ROOT / "activities" / "pour.xml", ws / "pour.xml")
    server = subprocess.Popen([sys.executable, "-m", "phast", "studio", "--workspace", str(ws),
                               "--port", "0", "--no-browser"], stdout=subprocess.PIPE, text=True)
    try:
        assert server.stdout is not None
        url = re.sub(r"^studio: ", "", server.stdout.readline().strip())
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium, args=ARGS)
            page = browser.new_page(viewport={"width": 1500, "height": 1000})
            page.goto(url)
            page.wait_for_selector("body[data-ready=true]", timeout=30000)
            page.click("#tab-run")
            page.select_option("#run-tree", "pour.xml")
            page.select_option("#run-sim", sim)
            page.select_option("#run-operator", operator)
            page.click("#run-start")
            page.wait_for_selector("#run-state[data-state=running]", timeout=60000)
            page.wait_for_function("() => window.phastStudio.runs.received.frames > 0",
                                   timeout=60000)
            wall0, cpu0 = time.perf_counter(), cpu_s(server.pid)
            page.wait_for_selector("#run-state[data-state=done]", timeout=180000)
            wall1, cpu1 = time.perf_counter(), cpu_s(server.pid)
            got = page.evaluate("() => window.phastStudio.runs.received")
            result = page.evaluate("() => window.phastStudio.runs.lastResult")
            page.wait_for_selector("#run-end[data-report]", timeout=120000)
            browser.close()
        fps = (got["frames"] - 1) * 1000.0 / max(1e-9, got["last"] - got["first"])
        pacing = (result or {}).get("pacing", {})
        return {"sim": sim, "operator": operator, "frames": got["frames"],
                "frames_per_s": round(fps, 1), "max_gap_ms": round(got["maxGapMs"], 1),
                "server_cpu_percent_of_one_core": round(100.0 * (cpu1 - cpu0) / (wall1 - wall0), 1),
                "streamed_s": round(wall1 - wall0, 2), "trial_s": (result or {}).get("time_s"),
                "missed_deadlines": pacing.get("missed_deadlines"),
                "max_late_ms": pacing.get("max_late_ms"), "cores": os.cpu_count()}
    finally:
        server.terminate()
        server.wait(15)
        shutil.rmtree(ws, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sim", default="mujoco")
    ap.add_argument("--operator", default="joystick")
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    ap.add_argument("--json", action="store_true", help="print JSON")
    args = ap.parse_args(argv)
    out = measure(args.sim, args.operator, args.chromium)
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"{out['sim']} run, {out['operator']}: the page received {out['frames_per_s']} "
              f"frames/s ({out['frames']} frames, longest gap {out['max_gap_ms']} ms); the server "
              f"used {out['server_cpu_percent_of_one_core']} % of one core while streaming "
              f"({out['cores']} cores)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
