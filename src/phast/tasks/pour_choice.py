"""Pouring into the cup the user means, one of several (docs/design.md §7).

The scene is pouring's (a grasped bottle holding ``fill_ml``, ``target_ml``,
``max_spill_fraction``, the liquid's ``discharge_coefficient``) with two or three cups, the
``goals``: open cylinders on the table (one is allowed: a randomised scene may have a single
cup). Each trial the operator means one of them: the scene's task setting ``meant_goal`` (an
index into ``goals``) if it has one (randomised scenes, :mod:`phast.tasks.pour.scenes`), else
drawn from the trial's seed (:meth:`PourChoiceTask.start`), so that every controller meets the
same goal in the same trial; the controller is not told.

The liquid is pouring's model: what lands in the meant cup is poured, what lands in another
cup is counted apart (``wrong_cup_ml``), the rest spilled. The trial ends when the meant cup
holds ``target_ml`` (success, if what missed it — spilled or in another cup — is at most
``max_spill_fraction`` of what left the bottle), when another cup does (failure: the wrong
cup), when the bottle is empty, or when the bottle's body touches a cup or another obstacle
(failure: a collision, :mod:`phast.tasks.collisions`; the cups are solid cylinders to it).

The simulated operator is pouring's (:class:`~phast.tasks.pour.PouringPlan`) aimed at the cup
it means; it knows which cup that is and sees the world, never the tree.
"""

from __future__ import annotations

import random
from collections.abc import Mapping, Sequence
from typing import Any

from phast.arith import jitable
from phast.arith.records import I8, field, merged
from phast.arith.tasks import implement_hooks
from phast.scene.model import Cylinder, Scene
from phast.tasks.base import Metric, TaskError, pour_problems
from phast.tasks.pour import PourTask, bottle_problems
from phast.tasks.pour import plan as pour_plan
from phast.tasks.pour.records import STATE as POUR_STATE
from phast.tasks.pour.step import pour_step
from phast.tasks.views import SummaryColumn, TaskViews
from phast.world import World

_GOAL_STREAM = 7
"""The random stream of the goal's draw (apart from the operator's noise streams)."""


STATE = merged("PourChoiceState", [field("goal_index", I8)], POUR_STATE)
"""Pouring's state (:data:`phast.tasks.pour.records.STATE`) with the index of the cup meant
first: a type of its own, whose step is :func:`choice_step`."""


@jitable
def choice_step(tp: Any, ts: Any, pose: Any, dt: float, data: Any) -> bool:
    """Pouring's step; over also when a cup not meant holds the target."""
    over = pour_step(tp, ts, pose, dt, data)
    for i in range(tp.n_others):
        if ts.other_ml[i] >= tp.target_ml:
            return True
    return over


implement_hooks(STATE, choice_step, pour_plan.pour_perceive, pour_plan.pour_decide)


def draw_goal(seed: int, candidates: int) -> int:
    """The index of the goal meant in the trial with ``seed``, among ``candidates``."""
    return random.Random(f"goal:{_GOAL_STREAM}:{int(seed)}").randrange(candidates)


class PourChoiceTask(PourTask):
    """Pour into the cup the operator means, among the scene's goals."""

    NAME = "pour_choice"
    TITLE = "Pouring into the cup meant"
    METRICS = (
        *PourTask.METRICS[:4],
        Metric("wrong_cup_ml", "volume that landed in a cup not meant", "ml", place="outcome"),
        Metric("goal_index", "which of the goals was meant (0-based)", kind="int",
               place="outcome"),
        Metric("right_cup", "1 if the cup that received most was the one meant", kind="int",
               place="outcome"),
        *PourTask.METRICS[4:],
        Metric("goal", "the cup meant", column=False),
    )
    CHANNEL = "/liquid"
    STATE = STATE
    SEEDED_START = True  # the cup meant is drawn from the seed

    def __init__(self, scene: Scene, world: World) -> None:
        self.goals = tuple(scene.goals)
        self.goal_index = 0
        super().__init__(scene, world)

    @classmethod
    def check_scene(cls, scene: Scene) -> None:
        where = scene.source or scene.name
        problems = bottle_problems(scene)
        if not scene.goals:
            problems.append("pouring into the cup meant needs at least one cup in goals")
        meant = scene.task_settings.get("meant_goal")
        if meant is not None and not (float(meant).is_integer()
                                      and 0 <= int(meant) < len(scene.goals)):
            problems.append(f"meant_goal {meant} is not an index into goals")
        for g in scene.goals:
            shape = scene.object(g).shape
            if not (isinstance(shape, Cylinder) and shape.open_top):
                problems.append(f"the goal {g!r} is not a cup (an open cylinder)")
        missing = [k for k in ("target_ml", "max_spill_fraction", "discharge_coefficient")
                   if k not in scene.task_settings]
        if missing:
            problems.append(f"the pouring settings lack {', '.join(missing)}")
        if not problems:
            problems.extend(pour_problems(scene, scene.goals))
        if problems:
            raise TaskError(f"{where}: " + "; ".join(problems))

    def aim(self, target: str, others: Sequence[str] = ()) -> None:
        if target == self.TARGET:  # the first aim, before the goal is drawn
            target, others = self.goals[0], self.goals[1:]
        super().aim(target, others)

    def start(self, seed: int = 0) -> None:
        meant = self.scene.task_settings.get("meant_goal")
        self.goal_index = (int(meant) if meant is not None
                           else draw_goal(seed, len(self.goals)))
        goal = self.goals[self.goal_index]
        self.aim(goal, [g for g in self.goals if g != goal])
        super().start(seed)
        self.state.goal_index = self.goal_index

    def outcome(self, time_s: float) -> tuple[bool, str]:
        self._liquid()
        liquid = self.liquid
        if self.obstacles.collided:
            return False, f"the bottle hit the {self.obstacles.hit}"
        if liquid.other_ml and max(liquid.other_ml) >= self.target_ml:
            return False, "poured into the wrong cup"
        if liquid.poured_ml < self.target_ml:
            return False, "bottle empty"
        within = time_s <= self.scene.time_limit_s + 1e-9
        missed = liquid.spilled_ml + sum(liquid.other_ml)
        spill_ok = missed <= self.max_spill_fraction * liquid.left_ml + 1e-9
        success = within and spill_ok
        return success, ("target reached in the cup meant" if success else
                         "target reached, but too much missed the cup" if within else
                         "target reached after the time limit")

    def metrics(self) -> dict[str, Any]:
        base = super().metrics()  # (the liquid's records taken from the state)
        wrong = round(sum(self.liquid.other_ml), 3)
        got = max(self.liquid.other_ml, default=0.0)
        out: dict[str, Any] = {}
        for m in self.METRICS:
            if m.name in base:
                out[m.name] = base[m.name]
        out["wrong_cup_ml"] = wrong
        out["goal_index"] = self.goal_index
        out["right_cup"] = int(self.liquid.poured_ml > 0.0 and self.liquid.poured_ml >= got)
        out["goal"] = self.target
        return {m.name: out[m.name] for m in self.METRICS}

    @classmethod
    def describe(cls, values: Mapping[str, Any]) -> str:
        text = PourTask.describe(values)
        if values.get("goal"):
            text = f"{text}, meant {values['goal']}" if text else f"meant {values['goal']}"
        if values.get("wrong_cup_ml"):
            text += f", {float(values['wrong_cup_ml']):.1f} ml in another cup"
        return text

    @classmethod
    def report_rows(cls, metrics: Mapping[str, Any]) -> list[tuple[str, str]]:
        return [("the cup meant", str(metrics.get("goal", ""))),
                *PourTask.report_rows(metrics),
                ("in another cup", f"{float(metrics.get('wrong_cup_ml', 0)):.1f} ml")]

    @classmethod
    def views(cls, scene: Scene) -> TaskViews:
        base = PourTask.views(scene)
        goal = scene.goals[0] if scene.goals else base.path_goal
        summary = (*base.summary,
                   SummaryColumn("right_cup_rate", "poured into the cup meant (share)", "right"))
        return TaskViews(base.figures, goal, base.typical, base.distributions, summary)

    @classmethod
    def aggregate(cls, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
        out = PourTask.aggregate(rows)
        right = [int(r["right_cup"]) for r in rows if r.get("right_cup") not in (None, "")]
        out["right_cup_rate"] = round(sum(right) / len(right), 4) if right else None
        return out

    @classmethod
    def targets(cls, summary: Sequence[Mapping[str, Any]]) -> list[tuple[str, bool | None]]:
        return []
