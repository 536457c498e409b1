"""Scenes: the objects a trial starts from, their shapes and keypoints, the grasp, the limits.

:mod:`phast.scene.model` is the model (:class:`Scene`, :class:`SceneObject`, shapes, limits);
:mod:`phast.scene.file` reads and validates scene files (:func:`load_scene`).
"""

from phast.scene.file import SceneError, load_scene, scene_beside, scene_from_dict
from phast.scene.model import (
    Cuboid,
    Cylinder,
    InputSettings,
    RobotLimits,
    SafetyLimits,
    Scene,
    SceneObject,
    Shape,
    Sphere,
    Table,
)

__all__ = [
    "Cuboid",
    "Cylinder",
    "InputSettings",
    "RobotLimits",
    "SafetyLimits",
    "Scene",
    "SceneError",
    "SceneObject",
    "Shape",
    "Sphere",
    "Table",
    "load_scene",
    "scene_beside",
    "scene_from_dict",
]
