"""Controllers compiled into the kernel: PHAST trees and guarded state machines.

A controller arrives as the tables of a :class:`~phast.eval.batch.program.ProgramArrays` —
features (a distance between two objects, an object's tilt), conditions (a feature compared
with a threshold), SCANs (a kind and its ports),
groups (a tree's phases, or a machine's states) owning ranges of them, and a machine's
transitions with their target and guards. Per tick the features are computed once into an
array and the conditions are comparisons on it; then:

* a **tree** (docs/design.md §3): the first phase whose conditions all hold is active; its SCANs
  compose, starting from the controlled object's current pose; no active phase is a hold;
* a **machine** (:mod:`phast.baselines.fsm`): the first transition out of the current
  state whose guards all hold fires; the (new) state's SCANs compose;
* a **shared-autonomy baseline** (``blend``, ``auto``, :mod:`phast.kernels.assist`): a
  tree (its one Direct phase) ticked with the input the baseline makes of the user's.

The conditions and SCANs are those of :mod:`phast.palette.conditions` and
:mod:`phast.palette.scans`, operation for operation. Objects are indices into the trial's
object arrays (``obj[o]`` a pose, ``radius[o]``, ``keypoints[o, k]`` in the body frame).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from phast.kernels.assist import AUTO, BLEND, assist_input
from phast.kernels.mathlib import (
    composed,
    hamilton,
    quat_axis_angle,
    rotated,
    unit_quat,
)
from phast.kernels.records import Pose7, Record

TREE, MACHINE = 0, 1
WORLD_FRAME, HAND_FRAME = 0, 1
"""The frame of a controller's angular input (``DirectController.frame``)."""
DISTANCE, TILT = 0, 1
LT, LE, GT, GE = 0, 1, 2, 3
DIRECT, PROJECT_TO_LINE, ROTATE_ABOUT = 0, 1, 2
RAD_TO_DEG = 180.0 / math.pi
_EPS = 1e-9



# Columns of the program tables (see phast.eval.batch.program.ProgramArrays).
F_KIND, F_A, F_B = 0, 1, 2
C_FEATURE, C_OP = 0, 1
S_KIND, S_OBJECT, S_TARGET, S_KEYPOINT = 0, 1, 2, 3
S_SPEED, S_RATE, S_MAX_TILT = 0, 1, 2
G_COND, G_COND_END, G_SCAN, G_SCAN_END, G_ACTIVE, G_TRANS, G_TRANS_END = range(7)
T_TARGET, T_GUARD, T_GUARD_END = 0, 1, 2


@njit(cache=True)
def features(feat_i: np.ndarray, obj: np.ndarray, out: np.ndarray) -> None:
    """The value of every feature the conditions compare, for the world ``obj`` now
    (``Distance.measure``: metres between origins; ``Tilt.measure``: degrees)."""
    for f in range(feat_i.shape[0]):
        a = feat_i[f, F_A]
        if feat_i[f, F_KIND] == DISTANCE:
            b = feat_i[f, F_B]
            dx = obj[a, 0] - obj[b, 0]
            dy = obj[a, 1] - obj[b, 1]
            dz = obj[a, 2] - obj[b, 2]
            out[f] = math.sqrt(dx * dx + dy * dy + dz * dz)
        else:
            qx = obj[a, 4]
            qy = obj[a, 5]
            cz = 1.0 - 2.0 * (qx * qx + qy * qy)
            out[f] = math.acos(1.0 if cz > 1.0 else (-1.0 if cz < -1.0 else cz)) * RAD_TO_DEG


@njit(cache=True)
def _all_hold(cond_i: np.ndarray, cond_v: np.ndarray, first: int, end: int,
              fv: np.ndarray) -> bool:
    """Whether conditions ``first .. end - 1`` all hold on the feature values ``fv``."""
    for c in range(first, end):
        x = fv[cond_i[c, C_FEATURE]]
        v = cond_v[c]
        op = cond_i[c, C_OP]
        if op == LT:
            held = x < v
        elif op == LE:
            held = x <= v
        elif op == GT:
            held = x > v
        else:
            held = x >= v
        if not held:
            return False
    return True


@njit(cache=True)
def _direct(pose: Pose7, u: np.ndarray, dims: int, dt: float, speed: float,
            rate: float) -> Pose7:
    k = speed * dt
    px = pose[0] + k * u[0]
    py = pose[1] + k * u[1]
    pz = pose[2] + k * u[2]
    if dims < 6 or (u[3] == 0.0 and u[4] == 0.0 and u[5] == 0.0):
        return (px, py, pz, pose[3], pose[4], pose[5], pose[6])
    a = rate * dt
    r0 = a * u[3]
    r1 = a * u[4]
    r2 = a * u[5]
    angle = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if angle < 1e-12:
        dw, dx, dy, dz = 1.0, 0.5 * r0, 0.5 * r1, 0.5 * r2
    else:
        s = 1.0 / angle
        dw, dx, dy, dz = quat_axis_angle(r0 * s, r1 * s, r2 * s, angle)
    w, x, y, z = hamilton(dw, dx, dy, dz, pose[3], pose[4], pose[5], pose[6])
    w, x, y, z = unit_quat(w, x, y, z)
    return (px, py, pz, w, x, y, z)


@njit(cache=True)
def _project_to_line(pose: Pose7, u: np.ndarray, dt: float, tx: float, ty: float, tz: float,
                     speed: float) -> Pose7:
    lx = tx - pose[0]
    ly = ty - pose[1]
    lz = tz - pose[2]
    n = math.sqrt(lx * lx + ly * ly + lz * lz)
    if n < _EPS:
        return pose
    lx /= n
    ly /= n
    lz /= n
    s = speed * dt * (u[0] * lx + u[1] * ly + u[2] * lz)
    if s > n:
        s = n
    return (pose[0] + s * lx, pose[1] + s * ly, pose[2] + s * lz, pose[3], pose[4], pose[5],
            pose[6])


@njit(cache=True)
def _rotate_about(pose: Pose7, u: np.ndarray, dt: float, lt0: float, lt1: float, lt2: float,
                  rim_radius: float, px: float, py: float, pz: float, rate: float,
                  max_tilt: float) -> Pose7:
    lo0, lo1, lo2 = pose[0], pose[1], pose[2]
    hx = lt0 - lo0
    hy = lt1 - lo1
    hn = math.sqrt(hx * hx + hy * hy)
    if hn < _EPS:
        return pose
    hx /= hn
    hy /= hn
    push = u[0] * hx + u[1] * hy
    if push == 0.0:
        return pose
    pcx = lt0 - rim_radius * hx
    pcy = lt1 - rim_radius * hy
    pcz = lt2
    l1x, l1y, l1z = lt0 - pcx, lt1 - pcy, lt2 - pcz
    l2x, l2y, l2z = lo0 - pcx, lo1 - pcy, lo2 - pcz
    rx = l1y * l2z - l1z * l2y
    ry = l1z * l2x - l1x * l2z
    rz = l1x * l2y - l1y * l2x
    fx, fy = -hy, hx
    rn = math.sqrt(rx * rx + ry * ry + rz * rz)
    if rn < 1e-6:
        rx, ry, rz = fx, fy, 0.0
    else:
        rx /= rn
        ry /= rn
        rz /= rn
        if rx * fx + ry * fy < 0.0:
            rx, ry, rz = -rx, -ry, -rz
    w, x, y, z = pose[3], pose[4], pose[5], pose[6]
    ux = 2.0 * (x * z + w * y)
    uy = 2.0 * (y * z - w * x)
    uz = 1.0 - 2.0 * (x * x + y * y)
    signed = math.atan2(-uy * rx + ux * ry, uz)
    angle = rate * dt * push
    if angle < 0.0:
        lowest = -signed if signed > 0.0 else 0.0
        if angle < lowest:
            angle = lowest
    else:
        room = max_tilt - signed
        if angle > room:
            angle = room if room > 0.0 else 0.0
    if angle == 0.0:
        return pose
    tx = 2.0 * (y * pz - z * py)
    ty = 2.0 * (z * px - x * pz)
    tz = 2.0 * (x * py - y * px)
    pv0 = lo0 + px + w * tx + (y * tz - z * ty)
    pv1 = lo1 + py + w * ty + (z * tx - x * tz)
    pv2 = lo2 + pz + w * tz + (x * ty - y * tx)
    rw, rqx, rqy, rqz = quat_axis_angle(rx, ry, rz, angle)
    o0, o1, o2 = rotated(rw, rqx, rqy, rqz, lo0 - pv0, lo1 - pv1, lo2 - pv2)
    nw, nx, ny, nz = hamilton(rw, rqx, rqy, rqz, w, x, y, z)
    nw, nx, ny, nz = unit_quat(nw, nx, ny, nz)
    return (pv0 + o0, pv1 + o1, pv2 + o2, nw, nx, ny, nz)


@njit(cache=True)
def _scan(scan_i: np.ndarray, scan_f: np.ndarray, j: int, pose: Pose7, u: np.ndarray,
          dims: int, dt: float, obj: np.ndarray, radius: np.ndarray,
          keypoints: np.ndarray) -> Pose7:
    kind = scan_i[j, S_KIND]
    if kind == DIRECT:
        return _direct(pose, u, dims, dt, scan_f[j, S_SPEED], scan_f[j, S_RATE])
    t = scan_i[j, S_TARGET]
    if kind == PROJECT_TO_LINE:
        return _project_to_line(pose, u, dt, obj[t, 0], obj[t, 1], obj[t, 2],
                                scan_f[j, S_SPEED])
    o = scan_i[j, S_OBJECT]
    kp = scan_i[j, S_KEYPOINT]
    return _rotate_about(pose, u, dt, obj[t, 0], obj[t, 1], obj[t, 2], radius[t],
                         keypoints[o, kp, 0], keypoints[o, kp, 1], keypoints[o, kp, 2],
                         scan_f[j, S_RATE], scan_f[j, S_MAX_TILT])


@njit(cache=True)
def hand_input(frame: int, obj: np.ndarray, c: int, u: np.ndarray, dims: int,
               out: np.ndarray) -> None:
    """The controller's input: ``u`` (``dims`` components) into ``out``; with ``frame``
    :data:`HAND_FRAME` the angular half of a 6-D input is about the controlled object's
    (``obj[c]``) own axes and is turned into the world frame, ``R(q) u[3:6]``
    (``HandFramePolicy.tick``)."""
    for j in range(dims):
        out[j] = u[j]
    if frame == HAND_FRAME and dims == 6 and (u[3] != 0.0 or u[4] != 0.0 or u[5] != 0.0):
        w0, w1, w2 = rotated(obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6], u[3], u[4], u[5])
        out[3] = w0
        out[4] = w1
        out[5] = w2


@njit(cache=True)
def _tables_tick(mode: int, feat_i: np.ndarray, cond_i: np.ndarray, cond_v: np.ndarray,
                 scan_i: np.ndarray, scan_f: np.ndarray, groups: np.ndarray, trans: np.ndarray,
                 s: Record, sc: Record, obj: np.ndarray, radius: np.ndarray,
                 keypoints: np.ndarray, u: np.ndarray, dims: int, dt: float,
                 fv: np.ndarray) -> tuple[int, Pose7]:
    """A tree's (``mode`` not :data:`MACHINE`) or a machine's tick on the input ``u``."""
    features(feat_i, obj, fv)
    c = sc.controlled
    pose = (obj[c, 0], obj[c, 1], obj[c, 2], obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6])
    group = -1
    if mode != MACHINE:
        for g in range(groups.shape[0]):
            if _all_hold(cond_i, cond_v, groups[g, G_COND], groups[g, G_COND_END], fv):
                group = g
                break
        active = group
    else:
        cur = s.current
        for tr in range(groups[cur, G_TRANS], groups[cur, G_TRANS_END]):
            if _all_hold(cond_i, cond_v, trans[tr, T_GUARD], trans[tr, T_GUARD_END], fv):
                cur = trans[tr, T_TARGET]
                s.current = cur
                s.fired += 1
                break
        group = cur
        active = groups[cur, G_ACTIVE]
    if group >= 0:
        for j in range(groups[group, G_SCAN], groups[group, G_SCAN_END]):
            pose = _scan(scan_i, scan_f, j, pose, u, dims, dt, obj, radius, keypoints)
    if sc.command_composed:
        pose = composed(pose[0], pose[1], pose[2], pose[3], pose[4], pose[5], pose[6],
                            sc.grasp_inv)
    return active, pose


@njit(cache=True)
def policy_tick(mode: int, feat_i: np.ndarray, cond_i: np.ndarray, cond_v: np.ndarray,
                scan_i: np.ndarray, scan_f: np.ndarray, groups: np.ndarray, trans: np.ndarray,
                s: Record, sc: Record, obj: np.ndarray, radius: np.ndarray,
                keypoints: np.ndarray, u: np.ndarray, dims: int, dt: float,
                fv: np.ndarray, data: np.ndarray) -> tuple[int, Pose7]:
    """One controller tick: the active phase (``-1`` none) and the end-effector command
    (``fv`` is scratch space for the feature values; ``data`` the batch's tables, where a
    shared-autonomy baseline finds its obstacles)."""
    if mode in (BLEND, AUTO):
        n = assist_input(mode, s, sc, obj, data, u, dims, dt)
        return _tables_tick(mode, feat_i, cond_i, cond_v, scan_i, scan_f, groups, trans, s, sc,
                            obj, radius, keypoints, s.assist_u, n, dt, fv)
    return _tables_tick(mode, feat_i, cond_i, cond_v, scan_i, scan_f, groups, trans, s, sc, obj,
                        radius, keypoints, u, dims, dt, fv)
