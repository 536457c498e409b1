"""One arithmetic, two callers: every component's maths, written once (docs/design.md §17).

The liquid, the kinematic arm, the input and safety stages, the palette's Conditions and
SCANs, the goal belief, the simulated operator, each task's step, perception and plan and the
baselines' policies are scalar functions over named records (:mod:`phast.arith.records`) and
tuples of floats (poses are ``((x, y, z), (w, x, y, z))``, :mod:`phast.geometry`). Two
engines call them:

* the **reference engine** (:mod:`phast.runtime`): plain Python calls them on the Python
  records its components own (:class:`~phast.sim.liquid.LiquidModel`,
  :class:`~phast.sim.kinematic.KinematicRobot`, the stages, the nodes' closures, ...), one
  trial at a time, with observers watching;
* the **batch engine** (:mod:`phast.kernels`): numba compiles the same functions into loops
  over many trials' rows of structured arrays.

What differs between the two is orchestration only. A function here is marked
:func:`jitable`: Python calls it as it is written, and the kernels compile it
(``numba.extending.register_jitable``) when they load. The rules that keep the two callers
equal to the bit: IEEE operations in the written order (no ``math.hypot``, no ``x ** 2``:
``math.sqrt(x * x + y * y)`` and ``x * x``), the C library's functions only (``sqrt``,
``sin``, ``acos``, ``atan2``, ``exp``), no ``min``/``max`` on values that may be NaN, flags
stored as ``1``/``0``, and a record's fields read and written by name only.
"""

from phast.jit import NUMBA_OPTIONS, jitable, marked, register_marked, when_compiling

__all__ = ["NUMBA_OPTIONS", "jitable", "marked", "register_marked", "when_compiling"]
