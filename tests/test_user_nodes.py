"""A node of a user's own whose arithmetic is jit-able runs on the batch engine too: the worked
example of docs/design.md §17 (a SCAN that lifts with the input's z, a Condition on the height
above another object), the same rows on both engines, and the fall-back of a node written in
plain Python only."""

from __future__ import annotations

from typing import Any

from phast.arith import jitable
from phast.controller import TreeController
from phast.eval import TrialSpec, run_spec
from phast.eval.batch import run_batch, unsupported_reason
from phast.eval.trials import BATCH, REFERENCE
from phast.palette import Port, Scan
from phast.palette.base import OP_PORT, Condition, ThresholdCondition
from phast.palette.conditions import Distance, Tilt
from phast.palette.scans import Direct, ProjectToLine, RotateAbout
from phast.tree import Phase, PhastTree


@jitable
def lift_step(pose: Any, u: Any, dims: int, dt: float, args: Any, objects: Any) -> Any:
    """Move straight up with the input's z, at ``args[0]`` m/s at full input."""
    (x, y, z), q = pose
    return ((x, y, z + args[0] * dt * u[2]), q)


@jitable
def height_above(args: Any, objects: Any) -> float:
    """How far ``objects[0]`` is above ``objects[1]`` (m), less ``args[0]``."""
    return objects[0][2] - objects[1][2] - args[0]


class UpLift(Scan):
    """Move straight up with the input's z (a user's SCAN with its arithmetic)."""

    ID = "UpLift"
    PORTS = (Port("object", "object", "the controlled object"),
             Port("speed", "float", "speed at full input", unit="m/s", default=0.05, low=0.0,
                  high=1.0))
    STEP = lift_step


class HeightOver(ThresholdCondition):
    """The height of ``object`` above ``other``, less ``offset`` (a user's Condition)."""

    ID = "HeightOver"
    FEATURE = "height_over"
    UNIT = "m"
    PORTS = (Port("object", "object", "the object"), Port("other", "object", "below it"),
             Port("offset", "float", "subtracted", unit="m", default=0.0, low=-1.0, high=1.0),
             OP_PORT, Port("value", "float", "threshold", unit="m", low=-10.0, high=10.0))
    MEASURE = height_above


class PlainPython(Condition):
    """A user's condition written in Python only (no MEASURE)."""

    ID = "PlainPython"

    def compile(self, world, board=None):  # type: ignore[no-untyped-def]
        return lambda: True


def _tree() -> TreeController:
    high = HeightOver("high", object="bottle", other="cup", offset=0.05, op="gt", value=0.0)
    return TreeController(PhastTree("Own", [
        Phase("lifted", [high, Distance("near", a="bottle", b="cup", op="le", value=0.5)],
              [ProjectToLine("to_cup", object="bottle", target="cup"),
               UpLift("down", object="bottle", speed=0.03)]),
        Phase("tip", [Tilt("tilted", object="bottle", op="gt", value=2.0)],
              [RotateAbout("pour", object="bottle", point="centre", target="cup")]),
        Phase("free", [], [Direct("move", object="bottle"),
                           UpLift("and_up", object="bottle", speed=0.02)]),
    ]), name="own")


def test_a_users_jitable_nodes_run_on_the_batch_engine_with_the_references_rows():
    ctrl = _tree()
    specs = [TrialSpec("own", op, 0, seed, policy=ctrl) for op in ("ideal", "joystick", "bci")
             for seed in (1, 2)]
    assert unsupported_reason(specs[0]) is None
    run = run_batch(specs)
    assert run.engines == [BATCH] * len(specs), run.reasons
    for spec, row in zip(specs, run.rows, strict=True):
        want = run_spec(spec)
        assert {k: v for k, v in row.items() if k != "engine"} == \
            {k: v for k, v in want.items() if k != "engine"}
    # both of the user's nodes decide: the condition switches phases, the SCAN moves
    times = [run_spec(spec)["phase_time_s"] for spec in specs[:2]]
    assert all(t["lifted"] > 1.0 and t["free"] > 1.0 for t in times), times


def test_a_users_node_in_python_only_falls_back_with_its_reason():
    tree = TreeController(PhastTree("Py", [Phase("p", [PlainPython("mine")],
                                                 [Direct("d", object="bottle")])]), name="py")
    spec = TrialSpec("py", "ideal", 0, 1, duration_s=0.5, policy=tree)
    why = unsupported_reason(spec)
    assert why is not None and "a user's node" in why
    assert run_batch([spec]).engines == [REFERENCE]
