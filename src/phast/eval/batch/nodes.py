"""What a program's nodes need of each trial's world, as the kernels' arrays
(:class:`~phast.kernels.policy.NodeArrays`).

Scenes may differ from trial to trial, so this is per trial: the pair model of each
clearance a node measures (``Clearance``, ``KeepOut``: the shapes of its two objects, one
:class:`~phast.collision.ClearanceQuery` per pair of shapes for the whole batch — the
kernels place both geoms before every distance, as the reference's query does), the table
of each path a node follows or measures (in the batch's data array, each distinct path
once), the path searches' hints (none yet), the beliefs (uniform over their candidates) and
the blackboard (empty).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from phast.arith.belief import BELIEF
from phast.collision import ClearanceQuery
from phast.eval.batch.program import BatchUnsupported, Program
from phast.kernels.policy import B_N, NodeArrays
from phast.paths import PathCurve
from phast.scene.model import Scene
from phast.shapes import Shape
from phast.tasks.base import DataBank


def needs_unsupported(program: Program, scene: Scene) -> str | None:
    """Why the program's nodes cannot run in ``scene`` (an object without a shape where a
    clearance is measured, a path the scene lacks), or ``None``."""
    needs = program.needs
    for a, b in needs.pairs:
        for name in (a, b):
            if not scene.has(name) or scene.object(name).shape is None:
                return f"{name!r} has no collision shape in the scene"
    names = {p.name for p in scene.paths}
    for name in needs.paths:
        if name not in names:
            return f"the scene has no path {name!r}"
    return None


def node_arrays(program: Program, n: int) -> NodeArrays:
    """The node arrays of ``n`` trials of ``program``, empty."""
    needs = program.needs
    pairs = max(1, len(needs.pairs))
    return NodeArrays(
        pairs=np.zeros((n, pairs, 5), dtype=np.int64),
        pair_off=np.zeros((n, pairs, 3)),
        fromto=np.zeros((n, pairs, 6)),
        paths=np.zeros((n, max(1, len(needs.paths)), 2), dtype=np.int64),
        hints=np.full((n, max(1, needs.hints)), -1, dtype=np.int64),
        beliefs=BELIEF.zeros((n, max(1, needs.beliefs))),
        board=np.full((n, max(1, len(needs.keys))), -1, dtype=np.int64),
    )


class PairModels:
    """The batch's pair models, one per pair of shapes (kept alive while the kernels run)."""

    def __init__(self) -> None:
        self._queries: dict[tuple[Shape, Shape], ClearanceQuery] = {}

    def query(self, a: Shape, b: Shape) -> ClearanceQuery:
        key = (a, b)
        if key not in self._queries:
            self._queries[key] = ClearanceQuery(a, b)
        return self._queries[key]


def _table(path: PathCurve) -> Callable[[], list[float]]:
    return lambda: path.table


def fill_nodes(nodes: NodeArrays, i: int, program: Program, scene: Scene, bank: DataBank,
               models: PairModels, goals: int) -> None:
    """Trial ``i``'s node arrays for ``scene`` (``goals``: a shared-autonomy baseline's
    candidates, which its belief starts uniform over)."""
    needs = program.needs
    why = needs_unsupported(program, scene)
    if why:
        raise BatchUnsupported(why)
    for p, (a, b) in enumerate(needs.pairs):
        sa, sb = scene.object(a).shape, scene.object(b).shape
        assert sa is not None and sb is not None
        query = models.query(sa, sb)
        nodes.pairs[i, p, :4] = query.addresses
        nodes.pairs[i, p, 4] = nodes.fromto[i, p].ctypes.data
        nodes.pair_off[i, p] = (query.offset_a, query.offset_b, query.bound_a + query.bound_b)
    for q, name in enumerate(needs.paths):
        path = next(x for x in scene.paths if x.name == name)
        at = bank.offset(("path", path.name, path.points), _table(path))
        nodes.paths[i, q] = (at, len(path.points))
    beliefs_i = program.arrays.beliefs_i
    for k in range(max(1, needs.beliefs)):
        count = int(beliefs_i[k, B_N]) if k < beliefs_i.shape[0] else goals
        b = nodes.beliefs[i, k]
        b["probs"][:] = 0.0
        if count:
            b["probs"][:count] = 1.0 / count
        b["best"] = 0
