"""What a trial's world gives a shared-autonomy baseline's program (``blend``, ``auto``):
its candidate goals and, per goal, the obstacles the robot lifts the controlled object over
on its way there, as :mod:`phast.kernels.assist` reads them.

Scenes may differ from trial to trial, so this is per trial: the candidates are the world's
cups (or the ones the controller names), the obstacle boxes are computed by the reference's
own :func:`~phast.baselines.blend.obstacle_boxes` from the trial's world, as the policy does
when it is bound (or, for ``auto``, when it locks its goal: the objects other than the
controlled one do not move), and go into the batch's ``data`` array
(:class:`~phast.tasks.base.DataBank`, each distinct table once) with their offset and count
in the trial record.
"""

from __future__ import annotations

from collections.abc import Callable

from phast.baselines.blend import goal_candidates, obstacle_boxes
from phast.eval.batch.program import Assist, Layout, Program
from phast.kernels.records import MAX_GOALS, Record
from phast.tasks.base import DataBank
from phast.world import World, WorldObject


def _candidates(assist: Assist, world: World) -> list[WorldObject]:
    return goal_candidates(world, assist.candidates)


def assist_unsupported(program: Program, world: World) -> str | None:
    """Why ``program`` cannot run in ``world`` (too many candidate goals), or ``None``."""
    if program.assist is None:
        return None
    n = len(_candidates(program.assist, world))
    if n > MAX_GOALS:
        return (f"controller {program.name!r} weighs {n} candidate goals in this scene (the "
                f"kernels weigh at most {MAX_GOALS})")
    return None


def _table(boxes: tuple[tuple[float, ...], ...]) -> Callable[[], tuple[tuple[float, ...], ...]]:
    return lambda: boxes


def fill_assist(rec: Record, world: World, layout: Layout, program: Program,
                bank: DataBank) -> None:
    """Write a trial's shared-autonomy fields of its ``TRIAL`` record ``rec`` (nothing for a
    program that is not a shared-autonomy baseline)."""
    assist = program.assist
    if assist is None:
        return
    obj = world.get(world.controlled)
    cands = _candidates(assist, world)
    if len(cands) > MAX_GOALS:
        raise ValueError(assist_unsupported(program, world))
    goal = [0] * MAX_GOALS
    first = [0] * MAX_GOALS
    count = [0] * MAX_GOALS
    for k, c in enumerate(cands):
        goal[k] = layout.index(c.name)
        boxes = tuple(obstacle_boxes(world, [c.name])) if assist.avoid else ()
        if boxes:
            first[k] = bank.offset(("assist-boxes", boxes), _table(boxes))
            count[k] = len(boxes)
    rec["assist"] = (*assist.constants, obj.height_m, obj.radius_m)
    rec["n_goals"] = len(cands)
    rec["goal"] = goal
    rec["goal_boxes"] = first
    rec["goal_n_boxes"] = count
