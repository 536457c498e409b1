"""A PHAST world as Foxglove sees it: a frame per world object, shapes as scene entities.

Every object of the :class:`~phast.world.World` (``ee``, ``bottle``, ``cup``, ...) is a frame
of that name whose parent is ``world``; :meth:`WorldView.transforms` gives their poses.
Objects are drawn from :class:`Shape` s given per object — a box or a cylinder, placed in
the object's frame — so any simulation, also one without a physics model of its own (the
kinematic world), shows its scene in Foxglove's 3D panel. :func:`pour_shapes` gives the
shapes of the pouring scene (table, cup, bottle, end effector).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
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
from phast.scene import Scene
from phast.world import World

ShapeKind = Literal["box", "cylinder", "sphere"]


@dataclass(frozen=True, slots=True)
class Shape:
    """A primitive in an object's frame: ``size_m`` is the box's edges, the cylinder's
    (diameter, diameter, height) along its z axis, or the sphere's diameters; ``pose`` places
    its centre; ``rgba`` in [0, 1]."""

    kind: ShapeKind
    size_m: tuple[float, float, float]
    pose: Pose = IDENTITY_POSE
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)


def pour_shapes(scene: Scene) -> dict[str, tuple[Shape, ...]]:
    """The pouring scene: the table (in ``world``), the cup (origin at the centre of its
    opening), the bottle (origin at its centre) and a small marker for the end effector."""
    t = scene.table
    thick = 0.03
    table = Shape("box", (t.size_m[0], t.size_m[1], thick),
                  Pose((t.center_m[0], t.center_m[1], t.top_z_m - 0.5 * thick),
                       (1.0, 0.0, 0.0, 0.0)), (0.62, 0.45, 0.30, 1.0))
    c = scene.cup
    cup = Shape("cylinder", (2 * c.radius_m, 2 * c.radius_m, c.height_m),
                Pose((0.0, 0.0, -0.5 * c.height_m), (1.0, 0.0, 0.0, 0.0)),
                (0.93, 0.93, 0.90, 0.9))
    b = scene.bottle
    bottle = Shape("cylinder", (2 * b.radius_m, 2 * b.radius_m, b.height_m),
                   rgba=(0.55, 0.8, 0.55, 0.7))
    ee = Shape("sphere", (0.03, 0.03, 0.03), rgba=(0.15, 0.35, 0.8, 1.0))
    return {WORLD_FRAME: (table,), "cup": (cup,), "bottle": (bottle,), "ee": (ee,)}


def _color(rgba: Sequence[float]) -> Color:
    return Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


class WorldView:
    """Frames and entities of a world's objects. ``shapes``: what to draw in each frame
    (``world`` or an object's name); entities are named by the frame (``world`` → ``table``
    when it holds one box, as in :func:`pour_shapes`)."""

    def __init__(self, world: World, shapes: Mapping[str, Sequence[Shape]],
                 entity_names: Mapping[str, str] | None = None) -> None:
        unknown = [f for f in shapes if f != WORLD_FRAME and not world.has(f)]
        if unknown:
            raise ValueError(f"shapes for frames the world does not have: {', '.join(unknown)}")
        self.world = world
        self.shapes = {f: tuple(s) for f, s in shapes.items()}
        names = {WORLD_FRAME: "table"} if entity_names is None else dict(entity_names)
        self.entity_names = {f: names.get(f, f) for f in self.shapes}
        self.objects = tuple(world.names())

    @property
    def entity_ids(self) -> tuple[str, ...]:
        return tuple(self.entity_names.values())

    def scene_update(self, t_ns: int) -> SceneUpdate:
        entities = []
        ts = timestamp(t_ns)
        for frame, shapes in self.shapes.items():
            cubes, cylinders, spheres = [], [], []
            for s in shapes:
                pose = foxglove_pose(s.pose)
                if pose is None or not all_finite(s.size_m):
                    continue
                size = Vector3(x=s.size_m[0], y=s.size_m[1], z=s.size_m[2])
                color = _color(s.rgba)
                if s.kind == "box":
                    cubes.append(CubePrimitive(pose=pose, size=size, color=color))
                elif s.kind == "cylinder":
                    cylinders.append(CylinderPrimitive(pose=pose, size=size, bottom_scale=1.0,
                                                       top_scale=1.0, color=color))
                else:
                    spheres.append(SpherePrimitive(pose=pose, size=size, color=color))
            entities.append(SceneEntity(timestamp=ts, frame_id=frame, id=self.entity_names[frame],
                                        frame_locked=True, cubes=cubes, cylinders=cylinders,
                                        spheres=spheres))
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
