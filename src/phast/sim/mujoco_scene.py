"""The MuJoCo pouring scene: a Kinova JACO arm and hand at a table with a cup and a bottle.

The arm and hand are the models shipped with the installed ``dm_control`` package
(``dm_control/third_party/kinova``). They are loaded from that package at run time — nothing is
copied into this repository — and completed here with :class:`mujoco.MjSpec`: position servos on
the six arm joints and the three fingers, gravity compensation, a tool site, a camera. Table, cup
and bottle are built from the objects of a :class:`phast.scene.Scene`: every open cylinder (a
cup) becomes a static vessel, the grasped cylinder (the bottle) a free body held by the hand.

Frames (as in :mod:`phast.scene`): world x forward, y left, z up, metres. The arm's base stands
at the world origin (the base plate's underside at z = 0, level with the table top, as on a
table- or wheelchair-mounted JACO beside the table). The table top is at ``table.top_z_m``.

Tool frame (site ``tool``, on the hand): its origin is the centre of the grasp, between the
fingers, 18 cm out along the hand's axis; its **x axis** points out of the palm (the
approach direction) and its **z axis** runs along the grasped cylinder's axis, across the
fingers. So the identity orientation is "hand pointing forward, bottle upright", and with the
scene's default grasp offset (identity) the tool frame *is* the bottle frame.

Reach with the hand-forward grasp (tool x along world x, bottle upright): the default scene's
start, the cup and the space above and beside it are reachable; hand-forward poses close to the
base are not — at the bottle's height roughly x < 0.5 m for |y| < 0.1 m and x < 0.4 m for
y < -0.1 m (joint 3, the elbow, would have to fold past its limit). The straight line from the
default start to the cup grazes that region; the arm goes round its edge. :data:`HOME_QPOS`
selects the one of the start pose's IK solutions (elbow and wrist branches) from which the arm
gets to the cup and pours.

The bottle is a free body held by a weld equality to the hand. Contacts between the bottle and
the hand and fingers are excluded so the fingers (closed to the bottle's radius, see
:func:`finger_closure_for_radius`) never fight the weld. The bottle (payload) is gravity
compensated like the arm links, as the arm's controller would do with a configured payload.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from functools import lru_cache
from importlib.util import find_spec
from pathlib import Path

# A headless Linux machine has no display for GLFW; pick EGL unless the user chose otherwise.
# This must happen before the first ``import mujoco`` (which reads MUJOCO_GL once).
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from phast.scene import Cuboid, Cylinder, Scene, SceneObject, Sphere

# --- the arm -------------------------------------------------------------------------------

ARM_JOINTS: tuple[str, ...] = ("joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6")
"""The six arm joints, base to wrist."""

FINGER_JOINTS: tuple[str, ...] = ("hand/finger_1", "hand/finger_2", "hand/finger_3")
FINGER_BODIES: tuple[str, ...] = (
    "hand/b_finger_1", "hand/b_finger_tip_1",
    "hand/b_finger_2", "hand/b_finger_tip_2",
    "hand/b_finger_3", "hand/b_finger_tip_3",
)
HAND_BODY = "hand/hand"
TOOL_SITE = "tool"
BOTTLE_BODY = "bottle"
CUP_BODY = "cup"
GRASP_WELD = "grasp"
VIEW_EE_BODY = "ee"
OVERVIEW_EYE = (1.75, 1.0, 0.95)
OVERVIEW_TARGET = (0.38, 0.04, 0.12)
"""Where the overview camera stands and what it looks at (world frame, m)."""

# Peak joint torques (N m) and maximum joint speeds (rad/s) of the JACO's actuators, from
# Kinova's datasheet as quoted by dm_control's JACO entity: KA-75+ for joints 1-3, KA-58 for 4-6.
MAX_TORQUE_NM: tuple[float, ...] = (30.5, 30.5, 30.5, 6.8, 6.8, 6.8)
MAX_SPEED_RAD_S: tuple[float, ...] = (math.radians(36.0),) * 3 + (math.radians(48.0),) * 3

# Joint acceleration limits (rad/s^2) for the servo references: what the peak torques can give
# the model's reflected rotor inertia (armature 4 and 2 kg m^2, plus the links) with torque to
# spare for friction and error correction: 30.5/4 = 7.6 and 6.8/2 = 3.4 rad/s^2 at most.
MAX_ACCEL_RAD_S2: tuple[float, ...] = (3.0, 3.0, 3.0, 2.0, 2.0, 2.0)

LIMIT_MARGIN_RAD = 0.05
"""The IK keeps the limited joints (2 and 3) this far inside their range: at the very end of
joint 3's range the upper arm and the wrist meshes touch."""

# Joint position servos: torque = kp (q_ref - q) + kv (qd_ref - qd). The joints carry a large
# reflected rotor inertia (armature 4 and 2 kg m^2 in the model) and Coulomb friction of 2 and
# 1 N m; kp is chosen so that friction leaves at most ~1 mrad of steady error per joint, and kv
# damps each joint critically for its armature.
SERVO_KP: tuple[float, ...] = (2000.0, 2000.0, 2000.0, 1000.0, 1000.0, 1000.0)
SERVO_KV: tuple[float, ...] = tuple(
    2.0 * math.sqrt(kp * arm) for kp, arm in zip(SERVO_KP, (4.0, 4.0, 4.0, 2.0, 2.0, 2.0),
                                                 strict=True)
)
FINGER_KP = 5.0
FINGER_TORQUE_NM = 1.0

TIMESTEP_S = 0.002
"""Physics timestep. A control period is simulated as several steps of this length."""

# The tool site in the hand body's frame: 18 cm out of the hand along its axis, where the three
# fingers close around a bottle with their tips curled in (a little beyond the model's
# "gripsite" at 15.9 cm, where the fingers would only touch a 7 cm bottle tangentially with
# their tips splayed), rotated so x = out of the palm (hand -z) and z = across the fingers
# (hand +x): a +90 degree rotation about the hand's y axis.
_TOOL_POS_IN_HAND = (0.0, 0.0, -0.18)
_TOOL_QUAT_IN_HAND = (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0)

# Seed of the start-pose inverse kinematics: of the start pose's distinct IK solutions, the only
# one from which the arm follows the default scene's path to the cup and pours (the others get
# stuck at the joint-3 limit or in a wrist singularity on the way).
HOME_QPOS: tuple[float, ...] = (1.68, 4.09, 1.32, 5.40, 4.43, 0.96)

_EMPTY_BOTTLE_KG = 0.05
_FLOOR_Z = -0.75          # below the table top; legs and the arm's pedestal reach down to it
_CUP_WALL_M = 0.004
_CUP_SEGMENTS = 20

# Collision bits: the arm model's own geoms use contype 3 / conaffinity 2 (they collide with
# each other and with bit 1); scene geoms use bit 1 both ways.
_SCENE_BITS = 1


class KinovaModelError(RuntimeError):
    """The JACO model files cannot be found in the installed dm_control package."""


def kinova_dir() -> Path:
    """Folder of dm_control's Kinova JACO model files (``jaco_arm.xml``, ``jaco_hand.xml``).

    Located through the import system without importing dm_control itself.
    """
    spec = find_spec("dm_control")
    if spec is None or not spec.submodule_search_locations:
        raise KinovaModelError(
            "the MuJoCo simulation needs the JACO arm model from the dm_control package: "
            "pip install dm-control"
        )
    root = Path(next(iter(spec.submodule_search_locations))) / "third_party" / "kinova"
    for name in ("jaco_arm.xml", "jaco_hand.xml"):
        if not (root / name).is_file():
            raise KinovaModelError(f"dm_control is installed but {root / name} is missing")
    return root


# --- building ------------------------------------------------------------------------------


def arm_spec(*, fingers: bool = True) -> mujoco.MjSpec:
    """The JACO arm with its three-finger hand and the tool site, base at the origin.

    No actuators, no scene. ``fingers=False`` leaves out the finger bodies: the kinematic model
    the inverse kinematics works on.
    """
    root = kinova_dir()
    spec = mujoco.MjSpec.from_file(str(root / "jaco_arm.xml"))
    hand = mujoco.MjSpec.from_file(str(root / "jaco_hand.xml"))
    spec.attach(hand, site=spec.site("wristsite"), prefix="hand/")
    hand_body = spec.body(HAND_BODY)
    hand_body.add_site(name=TOOL_SITE, pos=list(_TOOL_POS_IN_HAND),
                       quat=list(_TOOL_QUAT_IN_HAND), size=[0.008, 0.0, 0.0],
                       rgba=[0.1, 0.8, 0.2, 0.6], group=4)
    if not fingers:
        for name in FINGER_BODIES[::2]:
            spec.delete(spec.body(name))
    return spec


def _materials(spec: mujoco.MjSpec) -> None:
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, width=64, height=64,
                     rgb1=[0.78, 0.84, 0.92], rgb2=[0.35, 0.38, 0.44])
    spec.add_texture(name="floor_tex", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=256, height=256,
                     rgb1=[0.55, 0.56, 0.58], rgb2=[0.47, 0.48, 0.50])
    spec.add_texture(name="wood_tex", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT, width=64, height=64,
                     rgb1=[0.62, 0.45, 0.30], rgb2=[0.55, 0.40, 0.27],
                     mark=mujoco.mjtMark.mjMARK_RANDOM, random=0.05, markrgb=[0.5, 0.36, 0.24])
    floor = spec.add_material(name="phast_floor", rgba=[1, 1, 1, 1], texrepeat=[6, 6],
                              texuniform=1, reflectance=0.0)
    floor.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor_tex"
    wood = spec.add_material(name="phast_wood", rgba=[1, 1, 1, 1], texrepeat=[4, 4],
                             texuniform=1)
    wood.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "wood_tex"
    spec.add_material(name="phast_cup", rgba=[0.93, 0.93, 0.90, 1.0], specular=0.5,
                      shininess=0.6)
    spec.add_material(name="phast_glass", rgba=[0.55, 0.8, 0.55, 0.55], specular=0.8,
                      shininess=0.9)
    spec.add_material(name="phast_cap", rgba=[0.15, 0.35, 0.8, 1.0])
    spec.add_material(name="phast_metal", rgba=[0.35, 0.36, 0.38, 1.0], specular=0.4)
    spec.add_material(name="phast_obstacle", rgba=[0.72, 0.32, 0.22, 1.0], specular=0.3)
    spec.add_material(name="phast_water", rgba=[0.25, 0.5, 1.0, 0.6])


def _static_geom(body: mujoco.MjsBody, **kw: object) -> mujoco.MjsGeom:
    kw.setdefault("contype", _SCENE_BITS)
    kw.setdefault("conaffinity", _SCENE_BITS)
    kw.setdefault("condim", 3)
    return body.add_geom(**kw)


def _add_table(spec: mujoco.MjSpec, scene: Scene) -> None:
    world = spec.worldbody
    t = scene.table
    cx, cy = t.center_m
    hx, hy = 0.5 * t.size_m[0], 0.5 * t.size_m[1]
    thick = 0.03
    top = t.top_z_m
    _static_geom(world, name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                 pos=[0.0, 0.0, _FLOOR_Z], size=[3.0, 3.0, 0.05], material="phast_floor")
    _static_geom(world, name="table_top", type=mujoco.mjtGeom.mjGEOM_BOX,
                 pos=[cx, cy, top - 0.5 * thick], size=[hx, hy, 0.5 * thick],
                 material="phast_wood")
    leg_h = 0.5 * (top - thick - _FLOOR_Z)
    if leg_h > 0.0:
        for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
            _static_geom(world, name=f"table_leg_{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                         pos=[cx + sx * (hx - 0.04), cy + sy * (hy - 0.04), _FLOOR_Z + leg_h],
                         size=[0.025, 0.025, leg_h], material="phast_wood",
                         contype=0, conaffinity=0)
    # The arm's pedestal: from the floor up to the underside of the base plate at z = 0.
    ped_h = 0.5 * (0.0 - _FLOOR_Z)
    _static_geom(world, name="pedestal", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                 pos=[0.0, 0.0, _FLOOR_Z + ped_h], size=[0.055, ped_h],
                 material="phast_metal", contype=0, conaffinity=0)


def _add_cup(spec: mujoco.MjSpec, cup: SceneObject) -> None:
    """A static cup with its body origin at the centre of the opening (as in the world)."""
    body = spec.worldbody.add_body(name=cup.name, pos=list(cup.pose.position))
    _vessel_geoms(body, cup, cup.name)


def _vessel_geoms(body: mujoco.MjsBody, cup: SceneObject, prefix: str,
                  **kw: object) -> None:
    """A bottom and a ring of wall segments: a cup open at the top, origin at its opening."""
    c = cup.cylinder()
    r, h, w = c.radius_m, c.height_m, _CUP_WALL_M
    _static_geom(body, name=f"{prefix}_bottom", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                 pos=[0.0, 0.0, -h + 0.5 * w], size=[r + w, 0.5 * w], material="phast_cup",
                 **kw)
    half_chord = (r + w) * math.tan(math.pi / _CUP_SEGMENTS) + 0.0005
    for i in range(_CUP_SEGMENTS):
        a = 2.0 * math.pi * i / _CUP_SEGMENTS
        _static_geom(body, name=f"{prefix}_wall_{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                     pos=[(r + 0.5 * w) * math.cos(a), (r + 0.5 * w) * math.sin(a), -0.5 * h],
                     quat=[math.cos(0.5 * a), 0.0, 0.0, math.sin(0.5 * a)],
                     size=[0.5 * w, half_chord, 0.5 * h], material="phast_cup", **kw)


def _add_static_objects(spec: mujoco.MjSpec,
                        scene: Scene) -> tuple[list[SceneObject], list[SceneObject]]:
    """The cups and every other object with a collision shape but the grasped one; returns
    ``(vessels, others)``."""
    vessels = _vessels(scene)
    for cup in vessels:
        _add_cup(spec, cup)
    others = [o for o in scene.objects if o.name != scene.grasped and o not in vessels
              and o.shape is not None]
    for obj in others:
        _add_obstacle(spec, obj, "phast_metal" if obj.name in scene.goals else "phast_obstacle")
    return vessels, others


def _add_obstacle(spec: mujoco.MjSpec, obj: SceneObject, material: str) -> None:
    """A static object of the scene with its collision shape: a vase, a box, a ball, a tray."""
    shape = obj.shape
    body = spec.worldbody.add_body(name=obj.name, pos=list(obj.pose.position),
                                   quat=list(obj.pose.quat))
    if isinstance(shape, Cuboid):
        _static_geom(body, name=f"{obj.name}_box", type=mujoco.mjtGeom.mjGEOM_BOX,
                     size=[0.5 * v for v in shape.size_m], material=material)
    elif isinstance(shape, Sphere):
        _static_geom(body, name=f"{obj.name}_ball", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                     size=[shape.radius_m, 0.0, 0.0], material=material)
    elif isinstance(shape, Cylinder):
        _static_geom(body, name=f"{obj.name}_cylinder", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                     pos=[0.0, 0.0, shape.centre_z_m],
                     size=[shape.radius_m, 0.5 * shape.height_m], material=material)


def _add_bottle(spec: mujoco.MjSpec, bottle: SceneObject, *, mocap: bool = False,
                name: str = BOTTLE_BODY) -> None:
    """A free bottle, origin at its centre, body z up; a body, a shoulder, a neck and a cap.
    A grasped cup (an open cylinder) is a free cup with its water showing. ``mocap``: a body
    placed by the program instead (a view of a world simulated elsewhere)."""
    b = bottle.cylinder()
    body = spec.worldbody.add_body(name=name, pos=list(bottle.pose.position),
                                   quat=[1.0, 0.0, 0.0, 0.0], mocap=mocap)
    if not mocap:
        body.add_freejoint(name="bottle_free")
    if b.open_top:
        mass = _EMPTY_BOTTLE_KG + 1e-3 * bottle.contents_ml
        _vessel_geoms(body, bottle, "held", mass=mass / (_CUP_SEGMENTS + 1))
        level = min(1.0, bottle.contents_ml / b.capacity_ml) * (b.height_m - _CUP_WALL_M)
        if level > 0.0:
            body.add_geom(name="held_water", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                          pos=[0.0, 0.0, b.bottom_z_m + _CUP_WALL_M + 0.5 * level],
                          size=[b.radius_m - 0.001, 0.5 * level], material="phast_water",
                          contype=0, conaffinity=0, mass=1e-4)
        body.gravcomp = 1.0
        return
    r, h, rn = b.radius_m, b.height_m, b.opening_radius_m
    neck_len = min(0.03, 0.15 * h)
    shoulder_len = min(0.025, 0.12 * h)
    body_len = h - neck_len - shoulder_len
    mass = _EMPTY_BOTTLE_KG + 1e-3 * bottle.contents_ml
    z0 = -0.5 * h
    _static_geom(body, name="bottle_body", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                 pos=[0.0, 0.0, z0 + 0.5 * body_len], size=[r, 0.5 * body_len],
                 material="phast_glass", mass=0.85 * mass)
    shoulder_r = 0.5 * (r + rn)
    _static_geom(body, name="bottle_shoulder", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                 pos=[0.0, 0.0, z0 + body_len + 0.5 * shoulder_len],
                 size=[shoulder_r, 0.5 * shoulder_len], material="phast_glass",
                 mass=0.1 * mass)
    _static_geom(body, name="bottle_neck", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                 pos=[0.0, 0.0, 0.5 * h - 0.5 * neck_len], size=[rn + 0.002, 0.5 * neck_len],
                 material="phast_cap", mass=0.05 * mass)
    body.gravcomp = 1.0
    # Keypoints, for display (group 4 is hidden by default).
    for name, z in (("base", -0.5 * h), ("neck", 0.5 * h)):
        body.add_site(name=f"bottle_{name}", pos=[0.0, 0.0, z], size=[0.006, 0.0, 0.0],
                      rgba=[1.0, 0.2, 0.2, 0.8], group=4)


def _add_servos(spec: mujoco.MjSpec) -> None:
    for name, kp, kv, tmax in zip(ARM_JOINTS, SERVO_KP, SERVO_KV, MAX_TORQUE_NM, strict=True):
        act = spec.add_actuator(name=f"servo_{name}", target=name,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=kp, kv=kv)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-tmax, tmax]
    for name in FINGER_JOINTS:
        act = spec.add_actuator(name=f"servo_{name}", target=name,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=FINGER_KP, dampratio=1.0)
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [0.15, 1.35]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-FINGER_TORQUE_NM, FINGER_TORQUE_NM]


def _grasped(scene: Scene) -> SceneObject:
    if scene.grasped is None:
        raise ValueError("the MuJoCo scene needs an object in the hand")
    return scene.object(scene.grasped)


def _vessels(scene: Scene) -> list[SceneObject]:
    """The open cylinders that stand in the scene (cups), the grasped object excepted."""
    return [o for o in scene.objects if o.name != scene.grasped
            and isinstance(o.shape, Cylinder) and o.shape.open_top]


def build_spec(scene: Scene) -> mujoco.MjSpec:
    """The complete scene as an editable :class:`mujoco.MjSpec` (see the module docstring)."""
    spec = arm_spec()
    spec.modelname = "phast_jaco_pour"
    spec.option.timestep = TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.quality.shadowsize = 2048
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.45, 0.45, 0.45]
    spec.stat.center = [0.35, 0.05, 0.15]
    spec.stat.extent = 1.2
    _materials(spec)
    _add_table(spec, scene)
    vessels, others = _add_static_objects(spec, scene)
    _add_bottle(spec, _grasped(scene))
    spec.worldbody.add_light(name="sun", pos=[0.6, 0.4, 2.5], dir=[-0.2, -0.1, -1.0],
                             diffuse=[0.55, 0.55, 0.55], castshadow=True)
    spec.worldbody.add_camera(name="overview", pos=list(OVERVIEW_EYE),
                              xyaxes=_look_at_xyaxes(OVERVIEW_EYE, OVERVIEW_TARGET))
    static = {"world", "b_base", *(cup.name for cup in vessels), *(o.name for o in others)}
    for body in spec.bodies:
        if body.name not in static:
            body.gravcomp = 1.0
    # Fingers and palm must not fight the weld that holds the bottle.
    for name in (HAND_BODY, *FINGER_BODIES):
        spec.add_exclude(bodyname1=name, bodyname2=BOTTLE_BODY)
    _add_servos(spec)
    # The weld's relative pose is set at connect from the world's grasp offset.
    spec.add_equality(name=GRASP_WELD, type=mujoco.mjtEq.mjEQ_WELD,
                      objtype=mujoco.mjtObj.mjOBJ_BODY, name1=HAND_BODY, name2=BOTTLE_BODY,
                      data=[0.0] * 3 + [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0] + [1.0, 0.0],
                      solref=[0.004, 1.0], solimp=[0.95, 0.99, 0.001, 0.5, 2.0])
    return spec


def build_view_spec(scene: Scene) -> mujoco.MjSpec:
    """The scene's objects without the arm, for showing a world simulated elsewhere (the
    kinematic arm): table, cups and obstacles as in :func:`build_spec`, the grasped object (a body named as
    the object) and a small sphere at the end effector (body ``ee``) as mocap bodies the viewer
    places each frame."""
    spec = mujoco.MjSpec()
    spec.modelname = "phast_scene_view"
    spec.visual.quality.shadowsize = 1024
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.45, 0.45, 0.45]
    spec.stat.center = [0.35, 0.05, 0.15]
    spec.stat.extent = 1.2
    _materials(spec)
    _add_table(spec, scene)
    _add_static_objects(spec, scene)
    if scene.grasped is not None:
        _add_bottle(spec, _grasped(scene), mocap=True, name=scene.grasped)
    ee = spec.worldbody.add_body(name=VIEW_EE_BODY, mocap=True)
    ee.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.012, 0.0, 0.0],
                rgba=[0.95, 0.55, 0.1, 0.6], contype=0, conaffinity=0)
    spec.worldbody.add_light(name="sun", pos=[0.6, 0.4, 2.5], dir=[-0.2, -0.1, -1.0],
                             diffuse=[0.55, 0.55, 0.55], castshadow=True)
    spec.worldbody.add_camera(name="overview", pos=list(OVERVIEW_EYE),
                              xyaxes=_look_at_xyaxes(OVERVIEW_EYE, OVERVIEW_TARGET))
    return spec


def _look_at_xyaxes(eye: tuple[float, float, float],
                    target: tuple[float, float, float]) -> list[float]:
    fwd = np.subtract(target, eye)
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, (0.0, 0.0, 1.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    return [*right.tolist(), *up.tolist()]


# --- the compiled scene --------------------------------------------------------------------


@dataclass(frozen=True)
class SceneModel:
    """A compiled scene and the indices the robot needs."""

    model: mujoco.MjModel
    arm_qpos: np.ndarray          # qpos addresses of the six arm joints
    arm_dof: np.ndarray           # dof addresses of the six arm joints
    arm_ctrl: np.ndarray          # actuator ids of the arm servos
    finger_qpos: np.ndarray
    finger_ctrl: np.ndarray
    tool_site: int
    hand_body: int
    bottle_body: int
    bottle_qpos: int              # first qpos address of the bottle's free joint (7 values)
    bottle_dof: int
    cup_body: int                 # -1 when the scene has no object named cup
    grasp_weld: int
    finger_angle: float           # finger joint angle that closes the hand on the bottle
    joint_lower: np.ndarray       # arm joint limits (-inf/inf for the continuous joints)
    joint_upper: np.ndarray


def build_scene_model(scene: Scene) -> SceneModel:
    """Compile the scene (offline: every file comes from the installed packages)."""
    model = build_spec(scene).compile()
    arm_j = [model.joint(n).id for n in ARM_JOINTS]
    fin_j = [model.joint(n).id for n in FINGER_JOINTS]
    lower = np.where(model.jnt_limited[arm_j] == 1, model.jnt_range[arm_j, 0], -np.inf)
    upper = np.where(model.jnt_limited[arm_j] == 1, model.jnt_range[arm_j, 1], np.inf)
    bottle_j = model.joint("bottle_free").id
    sm = SceneModel(
        model=model,
        arm_qpos=np.array([model.jnt_qposadr[j] for j in arm_j]),
        arm_dof=np.array([model.jnt_dofadr[j] for j in arm_j]),
        arm_ctrl=np.array([model.actuator(f"servo_{n}").id for n in ARM_JOINTS]),
        finger_qpos=np.array([model.jnt_qposadr[j] for j in fin_j]),
        finger_ctrl=np.array([model.actuator(f"servo_{n}").id for n in FINGER_JOINTS]),
        tool_site=model.site(TOOL_SITE).id,
        hand_body=model.body(HAND_BODY).id,
        bottle_body=model.body(BOTTLE_BODY).id,
        bottle_qpos=int(model.jnt_qposadr[bottle_j]),
        bottle_dof=int(model.jnt_dofadr[bottle_j]),
        cup_body=_body_id(model, CUP_BODY),
        grasp_weld=model.equality(GRASP_WELD).id,
        finger_angle=0.0,
        joint_lower=lower,
        joint_upper=upper,
    )
    angle = finger_closure_for_radius(sm, _grasped(scene).cylinder().radius_m)
    return SceneModel(**{**sm.__dict__, "finger_angle": angle})


def _body_id(model: mujoco.MjModel, name: str) -> int:
    """The id of body ``name``, or -1 when the scene has none (a scene without a cup)."""
    try:
        return int(model.body(name).id)
    except KeyError:
        return -1


def finger_closure_for_radius(sm: SceneModel, radius_m: float) -> float:
    """Finger angle at which the fingers just touch a cylinder of ``radius_m`` in the grasp.

    The cylinder's axis is the tool z axis through the tool origin. Found by bisection on the
    finger meshes' distance from that axis (the fingers close monotonically).
    """
    model = sm.model
    data = mujoco.MjData(model)
    lo, hi = 0.15, 1.35
    geoms = [g for g in range(model.ngeom)
             if model.geom_bodyid[g] in {model.body(n).id for n in FINGER_BODIES}
             and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]

    def clearance(angle: float) -> float:
        data.qpos[sm.finger_qpos] = angle
        mujoco.mj_kinematics(model, data)
        p = data.site_xpos[sm.tool_site]
        axis = data.site_xmat[sm.tool_site].reshape(3, 3)[:, 2]
        best = np.inf
        for g in geoms:
            mid = model.geom_dataid[g]
            a, n = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
            v = model.mesh_vert[a:a + n] @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
            rel = v - p
            radial = rel - np.outer(rel @ axis, axis)
            best = min(best, float(np.min(np.linalg.norm(radial, axis=1))))
        return best - radius_m

    if clearance(hi) >= 0.0:
        return hi
    if clearance(lo) <= 0.0:
        return lo
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if clearance(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return lo


@lru_cache(maxsize=4)
def _ik_model_cached() -> mujoco.MjModel:
    return arm_spec(fingers=False).compile()


def build_ik_model() -> mujoco.MjModel:
    """The arm and hand without fingers: the kinematic model for inverse kinematics.

    Its qpos is exactly the six arm joints (same order as :data:`ARM_JOINTS`), and its tool site
    is the scene's tool site.
    """
    return _ik_model_cached()
