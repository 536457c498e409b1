"""The kernels' clearances (:mod:`phast.kernels.clearance`, the pouring task's collision
watch) against the reference's (:class:`phast.collision.ClearanceQuery`,
:class:`phast.tasks.collisions.ObstacleWatch`): the same bits, tick by tick."""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from phast.collision import ClearanceQuery
from phast.geometry import Pose, quat_from_axis_angle
from phast.kernels.clearance import bounding_radius, pair_distance, place_geom, query_addresses
from phast.kernels.task import DataBank
from phast.scene import scene_from_dict
from phast.shapes import Cuboid, Cylinder, Sphere
from phast.tasks.pour import PourTask
from phast.tasks.pour_compiled import PARAMS, POUR_COMPILED, STATE, watch_step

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
    pos = np.zeros(3)
    mat = np.zeros(9)
    place_geom(pose, off, pos, mat)
    return pair_distance(addr[0], addr[1], addr[2], addr[3], pos, mat)


@settings(max_examples=80, deadline=None)
@given(shapes, shapes, poses, poses)
@pytest.mark.slow
def test_a_pair_distance_is_the_querys(a, b, qa, qb):
    query = ClearanceQuery(a, b)
    pa, pb = _pose(*qa), _pose(*qb)
    want = query(pa, pb)
    query._place(1, pb, query._ob)  # the second geom is placed once, as the task's fill does
    addr = np.array(query_addresses(query), dtype=np.int64)
    got = _distance(addr, np.array([*pa.position, *pa.quat]), query._oa)
    assert got == want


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
        pos = np.zeros(3)
        mat = np.zeros(9)
        place_geom(np.array([*_pose(*q).position, *_pose(*q).quat]), query._oa, pos, mat)
        bound = float(np.linalg.norm(far - pos)) - bounding_radius(shape) - 1e-3
        assert d >= bound - 1e-9


@njit(cache=False)
def _watch(tp, ts, poses, out):  # type: ignore[no-untyped-def]
    for k in range(poses.shape[0]):
        out[k, 0] = watch_step(tp[0], ts[0], poses, k)
        out[k, 1] = ts[0].min_clearance_m
        out[k, 2] = ts[0].closest
        out[k, 3] = ts[0].hit


@settings(max_examples=60, deadline=None)
@given(st.sampled_from([(), ("box",), ("box", "ball", "jar")]),
       st.lists(poses, min_size=1, max_size=60))
@pytest.mark.slow
def test_the_watch_measures_like_the_tasks(extra, path):
    scene = _scene(extra)
    ours = PourTask(scene, scene.build_world())
    ours.start()
    ref = PourTask(scene, scene.build_world())
    ref.start()
    tp, ts = np.zeros(1, PARAMS), np.zeros(1, STATE)
    POUR_COMPILED.fill(tp[0], ts[0], ours, {}, DataBank())
    assert int(tp[0]["n_obst"]) == 1 + len(extra) and tp[0]["table"]
    arr = np.array([(*_pose(*q).position, *_pose(*q).quat) for q in path])
    got = np.zeros((len(path), 4))
    _watch(tp, ts, arr, got)
    watch = ref.obstacles
    bottle = ref.world.get("bottle")
    names = watch.names
    for k, q in enumerate(path):
        bottle.pose = _pose(*q)
        hit = watch.step()
        assert (bool(got[k, 0]), got[k, 1]) == (hit, watch.min_clearance_m), k
        assert (names[int(got[k, 2])] if got[k, 2] >= 0 else "") == watch.closest
        assert (names[int(got[k, 3])] if got[k, 3] >= 0 else "") == watch.hit
