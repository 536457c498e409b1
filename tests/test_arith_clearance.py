"""Clearances and the collision watch (phast.arith.clearance): MuJoCo's distance asked from
Python (ctypes) and from the compiled kernels (a bound symbol) is the same bits, the bounding
spheres of the skip rule hold their shapes, and the watch that skips far pairs reports what
the watch that asks every pair every tick reports, compiled and in Python."""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

import phast.kernels  # noqa: F401  (the arithmetic compiles)
from phast.arith.clearance import WATCH, WATCH_STATE, pair_distance, place_geom, watch_step
from phast.collision import ClearanceQuery, bounding_radius
from phast.geometry import Pose, quat_from_axis_angle
from phast.kernels.records import pose_at
from phast.scene import scene_from_dict
from phast.shapes import Cuboid, Cylinder, Sphere
from phast.tasks.collisions import ObstacleWatch
from phast.tasks.pour import PourTask

_BASE = tomllib.loads(resources.files("phast.data").joinpath("default_scene.toml").read_text())
_EXTRA = {
    "box": {"shape": "box", "size_m": [0.06, 0.05, 0.12], "position_m": [0.42, 0.05]},
    "ball": {"shape": "sphere", "radius_m": 0.03, "position_m": [0.62, 0.1, 0.03]},
    "jar": {"shape": "cylinder", "radius_m": 0.03, "height_m": 0.14,
            "position_m": [0.35, -0.1]},
}


def _scene(extra: tuple[str, ...]):  # type: ignore[no-untyped-def]
    data = dict(_BASE)
    data["objects"] = {name: _EXTRA[name] for name in extra}
    return scene_from_dict(data, "<test scene>")


def _pose(x: float, y: float, z: float, tilt: float, azimuth: float) -> Pose:
    return Pose((x, y, z), quat_from_axis_angle((-math.sin(azimuth), math.cos(azimuth), 0.0),
                                                tilt))


poses = st.tuples(st.floats(0.25, 0.75), st.floats(-0.4, 0.2), st.floats(0.0, 0.3),
                  st.floats(0.0, 3.1), st.floats(-math.pi, math.pi))
shapes = st.one_of(
    st.builds(Cylinder, st.floats(0.01, 0.08), st.floats(0.02, 0.3), st.floats(-0.1, 0.0)),
    st.builds(Cuboid, st.tuples(st.floats(0.01, 0.2), st.floats(0.01, 0.2),
                                st.floats(0.01, 0.2))),
    st.builds(Sphere, st.floats(0.01, 0.1)))


@njit(cache=False)
def _distance(addr, pose, off):  # type: ignore[no-untyped-def]
    pos, mat = place_geom(pose_at(pose), off)
    return pair_distance(addr[0], addr[1], addr[2], addr[3], pos, mat)


@settings(max_examples=80, deadline=None)
@given(shapes, shapes, poses, poses)
@pytest.mark.slow
def test_a_pair_distance_is_the_querys_compiled_and_in_python(a, b, qa, qb):
    query = ClearanceQuery(a, b)
    pa, pb = _pose(*qa), _pose(*qb)
    want = query(pa, pb)
    query.place_b(pb)  # the second geom is placed once, as a watch does
    addr = np.array(query.addresses, dtype=np.int64)
    got = _distance(addr, np.array([*pa.position, *pa.quat]), query.offset_a)
    assert got == want
    pos, mat = place_geom(pa, query.offset_a)
    assert pair_distance(*query.addresses, pos, mat) == want


@settings(max_examples=40, deadline=None)
@given(shapes, poses)
def test_a_bounding_sphere_holds_the_shape(shape, q):
    """The skip rule's lower bound: the distance between two shapes is never below their
    centres' distance less both bounding radii."""
    ball = Sphere(1e-3)
    query = ClearanceQuery(shape, ball)
    centre = np.array(q[:3])
    for k in range(12):
        direction = np.array([math.cos(k), math.sin(k), math.cos(3 * k)])
        direction /= np.linalg.norm(direction)
        far = centre + direction * (bounding_radius(shape) + 0.01)
        d = query(_pose(*q), Pose(tuple(far), (1.0, 0.0, 0.0, 0.0)))
        # The shape's centre is its geom's centre (a cylinder's is off the body origin).
        pos, _ = place_geom(_pose(*q), query.offset_a)
        bound = float(np.linalg.norm(far - np.array(pos))) - bounding_radius(shape) - 1e-3
        assert d >= bound - 1e-9


@settings(max_examples=150, deadline=None)
@given(shapes, shapes, poses, poses, poses, st.floats(0.0, 0.2))
def test_keep_out_returns_what_asking_returns_when_it_leaves_a_far_pair_unasked(a, b, qs, qn,
                                                                                qo, margin):
    """``KeepOut`` leaves the clearance of a pair whose bounding spheres are further apart
    than the margin unasked: the pose it returns is the one of asking (``bound`` infinite)."""
    from phast.arith.clearance import doubles_at
    from phast.arith.nodes import keep_out_step

    query = ClearanceQuery(a, b)
    bound = query.bound_a + query.bound_b
    pose, now, obstacle = (_pose(*q) for q in (qs, qn, qo))
    fromto = doubles_at(query.fromto, 6)  # the pair's closest points
    args = (query.addresses, query.offset_a, query.offset_b)
    skipped = keep_out_step(pose, now, obstacle, margin, *args, bound, fromto, query.fromto)
    asked = keep_out_step(pose, now, obstacle, margin, *args, math.inf, fromto, query.fromto)
    assert skipped == asked


@njit(cache=False)
def _watch(wp, ws, poses, out):  # type: ignore[no-untyped-def]
    for k in range(poses.shape[0]):
        out[k, 0] = watch_step(wp[0], ws[0], pose_at(poses[k]))
        out[k, 1] = ws[0].min_clearance_m
        out[k, 2] = ws[0].closest
        out[k, 3] = ws[0].hit


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([(), ("box",), ("box", "ball", "jar")]),
       st.lists(poses, min_size=1, max_size=60))
@pytest.mark.slow
def test_the_watch_that_skips_far_pairs_reports_what_asking_every_pair_does(extra, path):
    scene = _scene(extra)
    task = PourTask(scene, scene.build_world())
    task.start()
    watch = task.obstacles
    assert watch.params.n_obst == 1 + len(extra) and watch.params.table
    assert not watch.params.report_now
    every = watch.params.copy()
    every.report_now = 1
    wp, ws = WATCH.zeros(1), WATCH_STATE.zeros(1)
    WATCH.put(watch.params, wp[0])
    WATCH_STATE.put(watch.state, ws[0])
    arr = np.array([(*_pose(*q).position, *_pose(*q).quat) for q in path])
    got = np.zeros((len(path), 4))
    _watch(wp, ws, arr, got)
    skip_s, every_s = watch.state.copy(), watch.state.copy()
    for k, q in enumerate(path):
        pose = _pose(*q)
        hit = watch_step(watch.params, skip_s, pose)
        assert watch_step(every, every_s, pose) == hit
        assert (skip_s.min_clearance_m, skip_s.closest, skip_s.hit) == \
            (every_s.min_clearance_m, every_s.closest, every_s.hit), k
        assert (bool(got[k, 0]), got[k, 1], got[k, 2], got[k, 3]) == \
            (hit, skip_s.min_clearance_m, skip_s.closest, skip_s.hit), k


def test_far_pairs_are_really_left_unasked():
    scene = _scene(("box",))
    world = scene.build_world()
    skipping = ObstacleWatch(scene, world)  # no table: only the cup and the box are asked
    every = ObstacleWatch(scene, world, report_now=True)
    bottle = world.get("bottle")
    for pose in (_pose(0.55, 0.05, 0.2, 0.0, 0.0), _pose(0.3, -0.4, 0.3, 0.0, 0.0)):
        bottle.pose = pose
        skipping.step()
        every.step()
    # far from both after being near the cup: the skipping watch asked neither pair
    assert skipping.now_m == math.inf and 0.1 < every.now_m < math.inf
    assert (skipping.min_clearance_m, skipping.closest) == (every.min_clearance_m, every.closest)
