"""The study's design: which scenes and which participants every controller meets
(docs/design.md §16, ``--scenes default|random:N``, ``--participants M``).

With ``--scenes random:N`` the scenes are the task's randomised scenes ``0..N-1`` for the
sweep's seed (:meth:`~phast.tasks.base.Task.random_scene`); with ``default`` the one scene.
With ``--participants M`` each operator preset is ``M`` virtual participants drawn from the
shipped parameter file (:mod:`phast.inputs.participants`); without, the preset itself.

Trial number ``i`` of the sweep is scene ``j``, participant ``m`` and repetition ``r`` with
``i = (j·M + m)·trials + r``; its seed is :func:`~phast.eval.trials.trial_seed` ``(seed, i)``,
the same for every controller and operator. So every controller meets the same scenes,
participants and noise (paired trials). A sweep run again with a larger ``N`` (the same ``M``
and trials) keeps the trials it had: the scene index is outermost.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from phast.inputs.participants import (
    ParticipantError,
    draw_participants,
    load_distributions,
    participant_name,
    participant_table,
)
from phast.inputs.presets import OperatorPreset
from phast.inputs.registry import PRESETS
from phast.scene import Scene
from phast.tasks.base import Task, TaskError

DEFAULT_SCENE_ID = "default"


class DesignError(ValueError):
    """A ``--scenes`` or ``--participants`` value that cannot be used."""


def parse_scenes(spec: str) -> int | None:
    """``None`` for ``default``, ``N`` for ``random:N``; raises :class:`DesignError`."""
    if spec == DEFAULT_SCENE_ID:
        return None
    kind, _, count = spec.partition(":")
    if kind != "random" or not count.isdigit() or int(count) < 1:
        raise DesignError(f"--scenes must be 'default' or 'random:N' with N ≥ 1, not {spec!r}")
    return int(count)


@dataclass(frozen=True)
class Design:
    """The scenes (``(id, scene)``) and, per operator preset, the participants
    (``(name, preset)``) of a sweep."""

    scenes: tuple[tuple[str, Scene], ...]
    participants: dict[str, tuple[tuple[str, OperatorPreset], ...]]
    random_scenes: bool
    drawn_participants: bool

    @property
    def per_operator(self) -> int:
        return max((len(v) for v in self.participants.values()), default=1)

    def fingerprint(self, base: Scene, seed: int) -> dict[str, str]:
        """What results made with this design must share to be mixed (``N`` and ``M`` may
        grow: the fingerprint does not include them)."""
        base_data = asdict(base)
        base_data.pop("source", None)
        digest = hashlib.sha256(json.dumps(base_data, sort_keys=True, default=str).encode())
        out = {"scenes": "default" if not self.random_scenes
               else f"random seed {seed} around {digest.hexdigest()[:12]}"}
        if self.drawn_participants:
            text = json.dumps({k: [participant_table(p) for _, p in v]
                               for k, v in self.participants.items()}, default=str)
            out["participants"] = f"seed {seed}"
            out["participants_first"] = hashlib.sha256(text.encode()).hexdigest()[:12]
        return out


def make_design(base: Scene, task: type[Task], scenes: str, participants: int | None,
                operators: Sequence[str], seed: int) -> Design:
    """The design of a sweep (see the module docstring); raises :class:`DesignError`."""
    n = parse_scenes(scenes)
    if n is None:
        scene_list: tuple[tuple[str, Scene], ...] = ((DEFAULT_SCENE_ID, base),)
    else:
        try:
            scene_list = tuple((f"random:{j}", task.random_scene(base, seed, j))
                               for j in range(n))
        except TaskError as exc:
            raise DesignError(str(exc)) from None
    people: dict[str, tuple[tuple[str, OperatorPreset], ...]] = {}
    if participants is None:
        for op in operators:
            people[op] = ((op, PRESETS.get(op)),)
    else:
        if participants < 1:
            raise DesignError("--participants must be at least 1")
        try:
            dists = load_distributions()
        except ParticipantError as exc:
            raise DesignError(str(exc)) from None
        for op in operators:
            drawn = draw_participants(PRESETS.get(op), participants, seed, dists)
            people[op] = tuple((participant_name(op, i), p) for i, p in enumerate(drawn))
    return Design(scene_list, people, n is not None, participants is not None)


def design_tables(design: Design, task: type[Task]) -> dict[str, Any]:
    """The scenes and participants as plain data (``design.json``, the report's tables)."""
    scenes = {sid: {"name": scene.name, **task.scene_summary(scene)}
              for sid, scene in design.scenes}
    people = {op: {name: participant_table(p) for name, p in v}
              for op, v in design.participants.items()}
    return {"scenes": scenes, "participants": people}
