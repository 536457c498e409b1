"""A PHAST world as Foxglove sees it: a frame per world object, the scene's shapes as entities.

Every object of the :class:`~phast.world.World` (``ee`` and the scene's objects) is a frame of
that name whose parent is ``world``; :meth:`WorldView.transforms` gives their poses. The
entities are drawn from the scene model (docs/design.md §7): the table top as a box in
``world``, each object's :class:`~phast.scene.Cylinder` or :class:`~phast.scene.Cuboid` in its
own frame, frame-locked, and a small sphere at the end effector. So any robot — also one
without a physics model of its own, like the kinematic arm — shows its scene in Foxglove's 3D
panel. Vessels (cylinders open at the top) are drawn white, other cylinders translucent green,
boxes grey.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from foxglove.messages import (
    Color,
    CubePrimitive,
    CylinderPrimitive,
    FrameTransform,
    FrameTransforms,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    Vector3,
)

from phast.geometry import IDENTITY_POSE, Pose
from phast.interop.foxglove.finite import all_finite
from phast.interop.foxglove.messages import WORLD_FRAME, foxglove_pose, timestamp
from phast.scene import Cuboid, Cylinder, Scene
from phast.world import EE, World

PrimitiveKind = Literal["box", "cylinder", "sphere"]

TABLE_THICKNESS_M = 0.03
TABLE_ENTITY = "table"
WOOD = (0.62, 0.45, 0.30, 1.0)
VESSEL = (0.93, 0.93, 0.90, 0.9)
GLASS = (0.55, 0.80, 0.55, 0.7)
GREY = (0.6, 0.6, 0.62, 1.0)
EE_BLUE = (0.15, 0.35, 0.80, 1.0)


@dataclass(frozen=True, slots=True)
class Primitive:
    """A primitive in a frame: ``size_m`` is the box's edges, the cylinder's (diameter,
    diameter, height) along its z axis, or the sphere's diameters; ``pose`` places its centre
    in the frame; ``rgba`` in [0, 1]."""

    kind: PrimitiveKind
    size_m: tuple[float, float, float]
    pose: Pose = IDENTITY_POSE
    rgba: tuple[float, float, float, float] = GREY


def scene_primitives(scene: Scene) -> dict[str, tuple[Primitive, ...]]:
    """What to draw in each frame (``world``, the objects' names, ``ee``) for ``scene``."""
    t = scene.table
    out: dict[str, tuple[Primitive, ...]] = {WORLD_FRAME: (Primitive(
        "box", (t.size_m[0], t.size_m[1], TABLE_THICKNESS_M),
        Pose((t.center_m[0], t.center_m[1], t.top_z_m - 0.5 * TABLE_THICKNESS_M),
             (1.0, 0.0, 0.0, 0.0)), WOOD),)}
    for obj in scene.objects:
        shape = obj.shape
        if isinstance(shape, Cylinder):
            d = 2.0 * shape.radius_m
            centre = Pose((0.0, 0.0, shape.bottom_z_m + 0.5 * shape.height_m),
                          (1.0, 0.0, 0.0, 0.0))
            out[obj.name] = (Primitive("cylinder", (d, d, shape.height_m), centre,
                                       VESSEL if shape.open_top else GLASS),)
        elif isinstance(shape, Cuboid):
            out[obj.name] = (Primitive("box", shape.size_m),)
    out[EE] = (Primitive("sphere", (0.03, 0.03, 0.03), rgba=EE_BLUE),)
    return out


def _color(rgba: Sequence[float]) -> Color:
    return Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


class WorldView:
    """Frames and entities of a world's objects. ``primitives``: what to draw in each frame
    (``world`` or an object's name, see :func:`scene_primitives`); the entity drawn in
    ``world`` is the ``table``, the others are named by their frames."""

    def __init__(self, world: World, primitives: dict[str, tuple[Primitive, ...]]) -> None:
        unknown = [f for f in primitives if f != WORLD_FRAME and not world.has(f)]
        if unknown:
            raise ValueError(f"primitives for frames the world does not have: "
                             f"{', '.join(unknown)}")
        self.world = world
        self.primitives = primitives
        self.objects = tuple(world.names())

    @classmethod
    def of_scene(cls, world: World, scene: Scene) -> WorldView:
        return cls(world, scene_primitives(scene))

    @property
    def entity_ids(self) -> tuple[str, ...]:
        return tuple(TABLE_ENTITY if f == WORLD_FRAME else f for f in self.primitives)

    def scene_update(self, t_ns: int) -> SceneUpdate:
        """Every entity (static geometry, frame-locked to the objects' frames)."""
        entities = []
        ts = timestamp(t_ns)
        for frame, prims in self.primitives.items():
            cubes, cylinders, spheres = [], [], []
            for p in prims:
                pose = foxglove_pose(p.pose)
                if pose is None or not all_finite(p.size_m):
                    continue
                size = Vector3(x=p.size_m[0], y=p.size_m[1], z=p.size_m[2])
                color = _color(p.rgba)
                if p.kind == "box":
                    cubes.append(CubePrimitive(pose=pose, size=size, color=color))
                elif p.kind == "cylinder":
                    cylinders.append(CylinderPrimitive(pose=pose, size=size, bottom_scale=1.0,
                                                       top_scale=1.0, color=color))
                else:
                    spheres.append(SpherePrimitive(pose=pose, size=size, color=color))
            entities.append(SceneEntity(
                timestamp=ts, frame_id=frame, id=TABLE_ENTITY if frame == WORLD_FRAME else frame,
                frame_locked=True, cubes=cubes, cylinders=cylinders, spheres=spheres))
        return SceneUpdate(entities=entities)

    def transforms(self, t_ns: int) -> FrameTransforms | None:
        """Every object's pose in ``world`` (``None`` if a pose is not finite)."""
        ts = timestamp(t_ns)
        out = []
        objects = self.world.objects
        for name in self.objects:
            (x, y, z), (qw, qx, qy, qz) = objects[name].pose
            if not all_finite((x, y, z, qw, qx, qy, qz)):
                return None
            out.append(FrameTransform(timestamp=ts, parent_frame_id=WORLD_FRAME,
                                      child_frame_id=name, translation=Vector3(x=x, y=y, z=z),
                                      rotation=Quaternion(x=qx, y=qy, z=qz, w=qw)))
        return FrameTransforms(transforms=out)
