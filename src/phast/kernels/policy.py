"""Controllers compiled into the kernel: PHAST trees and guarded state machines as tables.

A controller arrives as the tables of a :class:`~phast.kernels.records.ProgramArrays`:
conditions (a kind, objects, a comparison and its threshold), SCANs (a kind, objects and
numbers), beliefs (a goal inference's candidates), groups (a tree's phases, or a machine's
states) owning ranges of them, and a machine's transitions with their target and guards.
Per tick:

* every goal inference's belief takes the tick's input (``InferGoal``'s watcher, whatever
  phase is active);
* a **tree** (docs/design.md §3): the first phase whose conditions all hold is active, its
  conditions evaluated in order until one fails (as the reference's closures are: a
  condition that is not reached is not measured); its SCANs compose, starting from the
  controlled object's current pose; no active phase is a hold;
* a **machine** (:mod:`phast.baselines.fsm`): the first transition out of the current
  state whose guards all hold fires; the (new) state's SCANs compose;
* a **shared-autonomy baseline** (``blend``, ``auto``, :mod:`phast.kernels.assist`): a
  tree (its one Direct phase) ticked with the input the baseline makes of the user's.

Every feature and step is the palette's own arithmetic (:mod:`phast.arith.nodes`). Objects
are indices into the trial's object arrays (``obj[o]`` a pose, ``radius[o]``,
``keypoints[o, k]`` in the body frame); a negative index ``-(k + 1)`` names the blackboard
entry ``k`` (``{goal}``), which holds an object index or ``-1`` (empty: a condition reading
it fails, a SCAN reading it leaves the pose as it is). What a node needs of each trial's
world is in the trial's node arrays (:class:`NodeArrays`): the pair models of clearances,
the paths' tables, the search hints, the beliefs and the blackboard.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from phast.arith.belief import belief_update
from phast.arith.clearance import clearance
from phast.arith.nodes import (
    direct_step,
    distance_xy_m,
    follow_path_step,
    hold_upright_step,
    keep_out_step,
    path_progress,
    project_step,
    rotate_step,
    tilt_deg,
)
from phast.geometry import distance, pose_compose, quat_rotate
from phast.kernels.assist import AUTO, BLEND, assist_input
from phast.kernels.compiled import kernel
from phast.kernels.records import MAX_GOALS, Record, pose_at, vec_at
from phast.kernels.user import call_measure, call_step

TREE, MACHINE = 0, 1
WORLD_FRAME, HAND_FRAME = 0, 1
"""The frame of a controller's angular input (``DirectController.frame``)."""
DISTANCE, DISTANCE_XY, TILT, PROGRESS, CLEARANCE, CONFIDENCE, USER = range(7)
"""Condition kinds (``USER``: a user's ``MEASURE``)."""
LT, LE, GT, GE = 0, 1, 2, 3
DIRECT, PROJECT_TO_LINE, ROTATE_ABOUT, FOLLOW_PATH, KEEP_OUT, HOLD_UPRIGHT, USER_STEP = range(7)
"""SCAN kinds (``USER_STEP``: a user's ``STEP``)."""
MAX_USER_OBJECTS = 8
"""Objects a node of a user's own may read, at most."""
SCRATCH = max(7 + 7 * MAX_USER_OBJECTS, 3 * MAX_GOALS + 6)
"""Doubles of the controller's scratch space: a belief's candidates' positions (and a
shared-autonomy baseline's input), or a user's node's pose and objects."""

# Columns of the program tables (see phast.kernels.records.ProgramArrays).
C_KIND, C_A, C_B, C_OP, C_SLOT, C_HINT = range(6)
S_KIND, S_OBJECT, S_TARGET, S_KEYPOINT, S_SLOT, S_HINT = range(6)
S_F0, S_F1, S_F2 = 0, 1, 2
G_COND, G_COND_END, G_SCAN, G_SCAN_END, G_ACTIVE, G_TRANS, G_TRANS_END = range(7)
T_TARGET, T_GUARD, T_GUARD_END = 0, 1, 2
B_OUTPUT, B_N, B_CANDIDATES = 0, 1, 2
B_RATIONALITY, B_MEMORY = 0, 1
U_ADDRESS, U_ARGS, U_OBJECTS, U_REFS = 0, 1, 2, 3
P_MODEL, P_DATA, P_XPOS, P_XMAT, P_FROMTO = range(5)


class NodeArrays(NamedTuple):
    """What the nodes of a batch's trials need of each trial's world and keep per trial
    (one row per trial):

    ``pairs`` ``[i, p]`` the pair model of clearance slot ``p`` (model, data, geom_xpos,
    geom_xmat and the closest points' addresses), ``pair_off`` ``[i, p]`` the two geoms'
    centres up their body z axes and the sum of their bounding radii, ``fromto`` ``[i, p]``
    the closest points (6);
    ``paths`` ``[i, q]`` path slot ``q``'s table (offset in the data, points); ``hints``
    ``[i, h]`` the segments the path searches found last; ``beliefs`` ``[i, b]`` the goal
    beliefs (:data:`~phast.arith.belief.BELIEF`); ``board`` ``[i, k]`` the blackboard's
    entries (object indices, ``-1`` empty)."""

    pairs: np.ndarray
    pair_off: np.ndarray
    fromto: np.ndarray
    paths: np.ndarray
    hints: np.ndarray
    beliefs: np.ndarray
    board: np.ndarray


@kernel
def _object(ref: int, board: np.ndarray) -> int:
    """The object a table names (``-1``: an empty blackboard entry)."""
    return ref if ref >= 0 else board[-ref - 1]


@kernel
def _gather(ui: np.ndarray, obj: np.ndarray, board: np.ndarray, out: np.ndarray) -> bool:
    """The poses of a user's node's objects into ``out`` (rows of 7); ``False`` when one
    names an empty entry."""
    for k in range(ui[U_OBJECTS]):
        o = _object(ui[U_REFS + k], board)
        if o < 0:
            return False
        for j in range(7):
            out[7 * k + j] = obj[o, j]
    return True


@kernel
def _user_measure(ui: np.ndarray, uf: np.ndarray, obj: np.ndarray, board: np.ndarray,
                  scratch: np.ndarray) -> float:
    """A user's ``MEASURE`` (NaN when an object it reads names an empty entry)."""
    if not _gather(ui, obj, board, scratch):
        return math.nan
    return call_measure(ui[U_ADDRESS], uf.ctypes.data, ui[U_ARGS], scratch.ctypes.data,
                        ui[U_OBJECTS])


@kernel
def _progress(ci: np.ndarray, a: int, obj: np.ndarray, paths: np.ndarray, hints: np.ndarray,
              data: np.ndarray) -> float:
    """``PathProgress`` of object ``a``; the path search moves its hint."""
    path = paths[ci[C_SLOT]]
    h = ci[C_HINT]
    value, seg = path_progress(data, path[0], path[1], vec_at(obj[a]), hints[h])
    hints[h] = seg
    return value


@kernel
def _clearance(p: int, a: int, b: int, obj: np.ndarray, pairs: np.ndarray,
               pair_off: np.ndarray) -> float:
    """The clearance (m) between objects ``a`` and ``b`` through pair model ``p``."""
    off = pair_off[p]
    return clearance(pairs[p], off[0], off[1], pose_at(obj[a]), pose_at(obj[b]), 0)[0]


@kernel
def _confidence(slot: int, beliefs: np.ndarray, beliefs_i: np.ndarray,
                board: np.ndarray) -> float:
    """``InferGoal``'s confidence in its best candidate, which it writes to its entry."""
    b = beliefs[slot]
    bi = beliefs_i[slot]
    best = b.best
    board[bi[B_OUTPUT]] = bi[B_CANDIDATES + best]
    return b.probs[best]


@kernel(inline=True)
def _all_hold(cond_i: np.ndarray, cond_v: np.ndarray, first: int, end: int,  # type: ignore[no-untyped-def]
              obj: np.ndarray, i: int, nodes: NodeArrays, prog, scratch: np.ndarray,
              data: np.ndarray) -> bool:
    """Whether conditions ``first .. end - 1`` all hold, evaluated in order (the first that
    fails ends it: a condition not reached is not measured, so its path search and its goal
    entry stay as they are). A feature naming an empty blackboard entry is NaN, which holds
    for no comparison."""
    board = nodes.board[i]
    for c in range(first, end):
        ci = cond_i[c]
        kind = ci[C_KIND]
        x = math.nan
        if kind == USER:
            x = _user_measure(prog.user_i[ci[C_SLOT]], prog.user_f[ci[C_SLOT]], obj, board,
                              scratch)
        elif kind == CONFIDENCE:
            x = _confidence(ci[C_SLOT], nodes.beliefs[i], prog.beliefs_i, board)
        else:
            a = ci[C_A] if ci[C_A] >= 0 else board[-ci[C_A] - 1]
            if a >= 0:
                if kind == TILT:
                    x = tilt_deg((obj[a, 3], obj[a, 4], obj[a, 5], obj[a, 6]))
                elif kind == PROGRESS:
                    x = _progress(ci, a, obj, nodes.paths[i], nodes.hints[i], data)
                else:
                    b = ci[C_B] if ci[C_B] >= 0 else board[-ci[C_B] - 1]
                    if b >= 0:
                        pa = (obj[a, 0], obj[a, 1], obj[a, 2])
                        pb = (obj[b, 0], obj[b, 1], obj[b, 2])
                        if kind == DISTANCE:
                            x = distance(pa, pb)
                        elif kind == DISTANCE_XY:
                            x = distance_xy_m(pa, pb)
                        else:
                            x = _clearance(ci[C_SLOT], a, b, obj, nodes.pairs[i],
                                           nodes.pair_off[i])
        op = ci[C_OP]
        v = cond_v[c]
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


@kernel
def _user_step(ui: np.ndarray, uf: np.ndarray, pose, u: np.ndarray, dims: int, dt: float,  # type: ignore[no-untyped-def]
               obj: np.ndarray, board: np.ndarray, scratch: np.ndarray):
    """A user's ``STEP`` on ``pose`` (the pose as it is when an object it reads names an
    empty entry)."""
    objects = scratch[7:]
    if not _gather(ui, obj, board, objects):
        return pose
    (scratch[0], scratch[1], scratch[2]), (scratch[3], scratch[4], scratch[5],
                                           scratch[6]) = pose
    call_step(ui[U_ADDRESS], scratch.ctypes.data, u.ctypes.data, dims, dt, uf.ctypes.data,
              ui[U_ARGS], objects.ctypes.data, ui[U_OBJECTS])
    return ((scratch[0], scratch[1], scratch[2]),
            (scratch[3], scratch[4], scratch[5], scratch[6]))


@kernel
def _follow(si: np.ndarray, sf: np.ndarray, pose, u: np.ndarray, dt: float,  # type: ignore[no-untyped-def]
            paths: np.ndarray, hints: np.ndarray, data: np.ndarray):
    """``FollowPath`` on ``pose``; the path search moves its hint."""
    path = paths[si[S_SLOT]]
    h = si[S_HINT]
    moved, seg = follow_path_step(pose, u, dt, data, path[0], path[1], hints[h], sf[S_F0],
                                  sf[S_F1])
    hints[h] = seg
    return moved


@kernel
def _keep_out(p: int, margin: float, pose, now, t: int, obj: np.ndarray,  # type: ignore[no-untyped-def]
              pairs: np.ndarray, pair_off: np.ndarray, fromto: np.ndarray):
    """``KeepOut`` of object ``t`` through pair model ``p`` on ``pose``."""
    off = pair_off[p]
    addr = pairs[p]
    return keep_out_step(pose, now, pose_at(obj[t]), margin, addr, off[0], off[1], off[2],
                         fromto[p], addr[P_FROMTO])


@kernel(inline=True)
def _scan(si: np.ndarray, sf: np.ndarray, pose, now, u: np.ndarray, dims: int,  # type: ignore[no-untyped-def]
          dt: float, obj: np.ndarray, radius: np.ndarray, keypoints: np.ndarray, i: int,
          nodes: NodeArrays, prog, scratch: np.ndarray, data: np.ndarray):
    """SCAN ``si`` (numbers ``sf``) on the composed ``pose``; ``now`` the controlled object's
    pose at the start of the tick. A SCAN whose target names an empty entry leaves the pose
    as it is."""
    kind = si[S_KIND]
    if kind == DIRECT:
        return direct_step(pose, u, dims, dt, sf[S_F0], sf[S_F1])
    if kind == HOLD_UPRIGHT:
        return hold_upright_step(pose, now, sf[S_F0])
    if kind == FOLLOW_PATH:
        return _follow(si, sf, pose, u, dt, nodes.paths[i], nodes.hints[i], data)
    board = nodes.board[i]
    if kind == USER_STEP:
        return _user_step(prog.user_i[si[S_SLOT]], prog.user_f[si[S_SLOT]], pose, u, dims, dt,
                          obj, board, scratch)
    t = si[S_TARGET] if si[S_TARGET] >= 0 else board[-si[S_TARGET] - 1]
    if t < 0:
        return pose
    if kind == PROJECT_TO_LINE:
        return project_step(pose, u, dt, (obj[t, 0], obj[t, 1], obj[t, 2]), sf[S_F0])
    if kind == ROTATE_ABOUT:
        kp = keypoints[si[S_OBJECT], si[S_KEYPOINT]]
        return rotate_step(pose, u, dt, (obj[t, 0], obj[t, 1], obj[t, 2]), radius[t],
                           (kp[0], kp[1], kp[2]), sf[S_F0], sf[S_F1])
    return _keep_out(si[S_SLOT], sf[S_F0], pose, now, t, obj, nodes.pairs[i],
                     nodes.pair_off[i], nodes.fromto[i])


@kernel
def hand_input(frame: int, obj: np.ndarray, c: int, u: np.ndarray, dims: int,
               out: np.ndarray) -> None:
    """The controller's input: ``u`` (``dims`` components) into ``out``; with ``frame``
    :data:`HAND_FRAME` the angular half of a 6-D input is about the controlled object's
    (``obj[c]``) own axes and is turned into the world frame, ``R(q) u[3:6]``
    (``HandFramePolicy.tick``)."""
    for j in range(dims):
        out[j] = u[j]
    if frame == HAND_FRAME and dims == 6 and (u[3] != 0.0 or u[4] != 0.0 or u[5] != 0.0):
        out[3], out[4], out[5] = quat_rotate((obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6]),
                                             (u[3], u[4], u[5]))


@kernel
def _watch(beliefs_i: np.ndarray, beliefs_f: np.ndarray, obj: np.ndarray, c: int, i: int,
           nodes: NodeArrays, u: np.ndarray, dt: float, scratch: np.ndarray) -> None:
    """Every goal inference's belief takes the tick's input (``scratch`` for the candidates'
    positions)."""
    goals = scratch[:3 * MAX_GOALS].reshape((MAX_GOALS, 3))
    for k in range(beliefs_i.shape[0]):
        bi = beliefs_i[k]
        n = bi[B_N]
        for j in range(n):
            g = bi[B_CANDIDATES + j]
            goals[j, 0] = obj[g, 0]
            goals[j, 1] = obj[g, 1]
            goals[j, 2] = obj[g, 2]
        belief_update(nodes.beliefs[i, k], vec_at(obj[c]), goals, n, u, dt,
                      beliefs_f[k, B_RATIONALITY], beliefs_f[k, B_MEMORY])


@kernel
def policy_tick(prog, s: Record, sc: Record, obj: np.ndarray, radius: np.ndarray,  # type: ignore[no-untyped-def]
                keypoints: np.ndarray, i: int, nodes: NodeArrays, u: np.ndarray, dims: int,
                dt: float, scratch: np.ndarray, data: np.ndarray):
    """One controller tick of trial ``i`` on the input ``u`` (``dims`` components): the
    active phase (``-1`` none) and the end-effector command (``scratch`` :data:`SCRATCH`
    doubles; ``data`` the batch's tables). A shared-autonomy baseline first makes its own
    input of the user's; then a tree (``prog.mode`` not :data:`MACHINE`) or a machine
    ticks."""
    mode = prog.mode
    if mode in (BLEND, AUTO):
        goals = scratch[:3 * MAX_GOALS].reshape((MAX_GOALS, 3))
        assisted = scratch[3 * MAX_GOALS:3 * MAX_GOALS + 6]
        dims = assist_input(mode, s, sc, obj, nodes.beliefs[i, 0], data, u, dims, dt, goals,
                            assisted)
        u = assisted
    groups = prog.groups
    cond_i, cond_v = prog.cond_i, prog.cond_v
    c = sc.controlled
    if prog.beliefs_i.shape[0] > 0:
        _watch(prog.beliefs_i, prog.beliefs_f, obj, c, i, nodes, u, dt, scratch)
    now = ((obj[c, 0], obj[c, 1], obj[c, 2]), (obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6]))
    group = -1
    if mode != MACHINE:
        for g in range(groups.shape[0]):
            if _all_hold(cond_i, cond_v, groups[g, G_COND], groups[g, G_COND_END], obj, i,
                         nodes, prog, scratch, data):
                group = g
                break
        active = group
    else:
        trans = prog.trans
        cur = s.current
        for tr in range(groups[cur, G_TRANS], groups[cur, G_TRANS_END]):
            if _all_hold(cond_i, cond_v, trans[tr, T_GUARD], trans[tr, T_GUARD_END], obj, i,
                         nodes, prog, scratch, data):
                cur = trans[tr, T_TARGET]
                s.current = cur
                s.fired += 1
                break
        group = cur
        active = groups[cur, G_ACTIVE]
    pose = now
    if group >= 0:
        scan_i, scan_f = prog.scan_i, prog.scan_f
        for j in range(groups[group, G_SCAN], groups[group, G_SCAN_END]):
            pose = _scan(scan_i[j], scan_f[j], pose, now, u, dims, dt, obj, radius, keypoints,
                         i, nodes, prog, scratch, data)
    if sc.command_composed:
        g = sc.grasp_inv
        (px, py, pz), (qw, qx, qy, qz) = pose_compose(pose, ((g[0], g[1], g[2]),
                                                             (g[3], g[4], g[5], g[6])))
    else:
        (px, py, pz), (qw, qx, qy, qz) = pose
    return active, (px, py, pz, qw, qx, qy, qz)
