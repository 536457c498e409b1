"""What a robot may offer Foxglove views beyond the Robot seam (docs/design.md §15).

A robot simulated in MuJoCo that exposes its compiled ``model`` (``mujoco.MjModel``) and its
``data`` (``mujoco.MjData``, current after every step) is drawn body by body, from its own
geoms, and its joints are recorded (:class:`~phast.interop.foxglove.mujoco_view.MujocoView`);
any other robot is drawn from the scene model (:mod:`.world_view`).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class MujocoBacked(Protocol):
    """A robot with a MuJoCo model and its state (checked with ``isinstance``)."""

    model: Any
    data: Any
