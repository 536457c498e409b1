"""``phast demo``: the corrected pouring tree, a simulated operator, the MuJoCo arm, a report.

The main job of the project in one call: run one closed-loop trial of ``activities/pour.xml``
on the default scene in the MuJoCo simulation of the Kinova JACO arm, show the tree live while
it runs, and write a report (metrics, figures, rendered frames, the phase map) at the end.
Another tree (``--tree activities/serve.xml``) runs in its own scene, the TOML file beside it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from rich.console import Console

from phast.baselines.registry import load_controller
from phast.controller import TreeController
from phast.observers.frames import FrameObserver
from phast.observers.live import LiveObserver
from phast.observers.trace import TraceObserver
from phast.report.page import write_trial_report
from phast.runtime.observer import Observer
from phast.runtime.result import TrialResult
from phast.runtime.trial import TrialConfig, run_trial
from phast.scene import load_scene, scene_beside

REPO_ACTIVITIES = Path(__file__).resolve().parents[2] / "activities"


class DemoError(RuntimeError):
    """The demo cannot start (its tree file is missing, the simulation is unavailable)."""


def default_tree() -> Path:
    """``activities/pour.xml`` of the working directory, else of this source checkout."""
    for candidate in (Path("activities") / "pour.xml", REPO_ACTIVITIES / "pour.xml"):
        if candidate.is_file():
            return candidate
    raise DemoError("activities/pour.xml not found: run the demo from the project's checkout "
                    "or pass --tree FILE")


@dataclass(frozen=True)
class DemoResult:
    result: TrialResult
    report: Path
    frames: int
    render_error: str | None


def run_demo(out_dir: str | Path = "reports/demo", *, tree: str | Path | None = None,
             operator: str = "joystick", seed: int = 0, sim: str = "mujoco",
             rate_hz: float = 100.0, realtime: bool = False, live: bool = True,
             console: Console | None = None, scene_path: str | None = None) -> DemoResult:
    """Run the demo trial and write its report into ``out_dir``."""
    tree_path = Path(tree) if tree is not None else default_tree()
    controller = load_controller(tree_path)
    if not isinstance(controller, TreeController):
        raise DemoError(f"{tree_path} is not a tree file")
    if scene_path is None:
        beside = scene_beside(tree_path)
        scene_path = None if beside is None else str(beside)
    scene = load_scene(scene_path)
    trace = TraceObserver()
    frames = FrameObserver(width=640, height=480)
    observers: list[Observer] = [trace, frames]
    if live:
        observers.append(LiveObserver(console=console))
    config = TrialConfig(controller, scene=scene, operator=operator, seed=seed, rate_hz=rate_hz,
                         sim=sim, realtime=realtime)
    result = run_trial(config, observers=observers)
    notes = [f"No rendered frames: {frames.error}"] if frames.error else []
    page = write_trial_report(out_dir, result, trace.trace, scene, frames.frames,
                              tree=controller.tree, tree_source=str(tree_path), notes=notes)
    return DemoResult(result, page, len(frames.frames), frames.error)
