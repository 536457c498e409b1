"""Predefined trajectories: the SCAN ``FollowPath`` and the Condition ``PathProgress``
(docs/design.md §5).

Both read a path the scene names (:class:`~phast.paths.PathCurve`: the curve through its
waypoints, parametrised by arc length ``σ ∈ [0, L]``). Each keeps the segment it found last
tick as a hint, so that finding the closest point costs a few segments per tick. Their
arithmetic is :mod:`phast.arith.nodes`' (the batch kernels' too).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from phast.arith.nodes import follow_path_step, path_progress
from phast.geometry import Pose
from phast.palette.base import OP_PORT, Scan, ScanFn, ThresholdCondition
from phast.palette.blackboard import Blackboard
from phast.palette.ports import Port
from phast.palette.registry import register
from phast.palette.scans import NOMINAL_SPEED_M_S
from phast.world import World

_new = tuple.__new__
_PATH = Port("path", "path", "a path named in the scene (waypoints in m)")


@register
class FollowPath(Scan):
    """Keep ``object`` on a predefined path: the input moves it forward or back along it.

    Let ``q`` be the object's position in the composed pose, ``σ₀`` the arc length of the
    path's closest point ``P(σ₀)``, ``t̂₀`` the unit tangent there and ``e₀ = q − P(σ₀)`` the
    object's offset from the path. With the user's displacement ``δ = speed·dt·u[0:3]``:

    - along the path: ``σ₁ = clamp(σ₀ + δ·t̂₀, 0, L)`` — the input's component along the
      tangent moves the object forward (or back) along the path, never past its ends;
    - off the path: ``e = e₀ + (δ − (δ·t̂₀) t̂₀)``, made normal to the path at ``σ₁``
      (``e ← e − (e·t̂₁) t̂₁``) and shortened to at most ``tolerance``:
      ``e₁ = e · min(1, tolerance/|e|)``;
    - the new position is ``P(σ₁) + e₁``; the orientation is kept.

    So the object is never farther than ``tolerance`` from the path (``|q₁ − P(σ₁)| =
    |e₁| ≤ tolerance``); with ``tolerance = 0`` it moves on the path itself. An object
    farther away than ``tolerance`` is brought onto the path's tube at the first tick (the
    safety stage spreads that over its speed limit). With no input, an object within
    ``tolerance`` stays where it is.
    """

    ID = "FollowPath"
    PORTS = (
        Port("object", "object", "the controlled object (the grasped object, else ee)"),
        _PATH,
        Port("speed", "float", "speed along the path at full input", unit="m/s",
             default=NOMINAL_SPEED_M_S, low=0.0, high=2.0, low_open=True),
        Port("tolerance", "float", "how far the object may leave the path", unit="m",
             default=0.0, low=0.0, high=1.0),
    )

    def compile(self, world: World, board: Blackboard | None = None) -> ScanFn:
        self._object(world)
        path = world.path(str(self.params["path"]))
        speed = float(self.params["speed"])
        tol = float(self.params["tolerance"])
        table = path.table
        n = len(path.points)
        hint = [-1]

        def follow_path(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            moved, hint[0] = follow_path_step(pose, u, dt, table, 0, n, hint[0], speed, tol)
            return moved if moved is pose else _new(Pose, moved)

        return follow_path


@register
class PathProgress(ThresholdCondition):
    """How far along ``path`` the object's closest point is, compared with ``value``.

    ``progress = σ / L``: the arc length of the path's point closest to the object's origin,
    over the path's length (0 at its start, 1 at its end). SUCCESS when
    ``progress <op> value``.
    """

    ID = "PathProgress"
    FEATURE = "progress"
    UNIT = ""
    DOMAIN = (0.0, 1.0)
    PORTS = (
        Port("object", "object", "the object whose progress is measured"),
        _PATH,
        OP_PORT,
        Port("value", "float", "threshold fraction of the path's length", low=0.0, high=1.0),
    )

    def feature_key(self) -> str:
        return f"{self.FEATURE}({self.params['object']},{self.params['path']})"

    def measure(self, world: World, board: Blackboard | None = None) -> Callable[[], float]:
        obj = world.get(str(self.params["object"]))
        path = world.path(str(self.params["path"]))
        table = path.table
        n = len(path.points)
        hint = [-1]

        def progress() -> float:
            value, hint[0] = path_progress(table, 0, n, obj.pose.position, hint[0])
            return value

        return progress
