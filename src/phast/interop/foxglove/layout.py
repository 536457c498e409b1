"""The Foxglove layout for PHAST recordings and live runs (``docs/foxglove-layout.json``).

Built with foxglove-sdk's layout API: the 3D panel (the scene, every frame, the command
pose) beside the active phase over time (a state-transitions panel of ``/tree/status``),
the task's plots (its per-tick series that its recorded state carries) and the event log.
Import the JSON file in Foxglove with *Layouts → Import from file*.
"""

from __future__ import annotations

import json
from collections.abc import Sequence

import foxglove.layouts as fl

from phast.formats.recording import COMMAND, TREE_STATUS
from phast.interop.foxglove.messages import WORLD_FRAME
from phast.interop.foxglove.output import LOG, SCENE
from phast.tasks.base import Task


def task_plots(task: type[Task]) -> list[tuple[str, str]]:
    """Message paths and labels of the task's series that its recorded state holds."""
    recorded = set(task.STATE_SCHEMA.get("properties", {}))
    return [(f"{task.CHANNEL}.{s.name}", f"{s.label} ({s.unit})" if s.unit else s.label)
            for s in task.SERIES if task.CHANNEL and s.name in recorded]


def recording_layout(plots: Sequence[tuple[str, str]]) -> fl.Layout:
    """The layout: 3D view | (active phase, ``plots``, event log)."""
    three_d = fl.ThreeDeePanel(title="Scene", config=fl.ThreeDeeConfig(
        follow_tf=WORLD_FRAME, fixed_frame=WORLD_FRAME,
        camera_state=fl.ThreeDeeCameraState(distance=2.2, phi=60.0, theta_offset=35.0,
                                            target=(0.35, 0.05, 0.1), perspective=True),
        topics={SCENE: fl.BaseRendererSceneUpdateTopicSettings(visible=True),
                COMMAND: fl.BaseRendererPoseTopicSettings(visible=True, type="axis",
                                                          axis_scale=0.5)},
    ))
    phases = fl.StateTransitionsPanel(title="Active phase", config=fl.StateTransitionsConfig(
        paths=[fl.StateTransitionsSeries(value=f"{TREE_STATUS}.phase", label="phase")],
    ))
    plot = fl.PlotPanel(title="Task", config=fl.PlotConfig(
        paths=[fl.PlotSeries(value=path, label=label) for path, label in plots],
        show_legend=True, x_axis_val="timestamp",
    ))
    log = fl.LogPanel(title="Events", config=fl.LogConfig(topic_to_render=LOG))
    side = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(proportion=1, content=phases),
        fl.SplitItem(proportion=2, content=plot),
        fl.SplitItem(proportion=1, content=log),
    ])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=three_d),
        fl.SplitItem(proportion=2, content=side),
    ]))


def layout_json(task: type[Task]) -> str:
    """The layout for ``task`` as the JSON text Foxglove imports (indented)."""
    return json.dumps(json.loads(recording_layout(task_plots(task)).to_json()), indent=2) + "\n"
