"""The MuJoCo scene: JACO arm and hand from dm_control, table, cup and bottle from the Scene."""

from __future__ import annotations

import math
import socket
from pathlib import Path

import mujoco
import numpy as np
import pytest

from phast.scene import load_scene
from phast.sim import mujoco_scene as ms

pytestmark = pytest.mark.mujoco

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def scene_model() -> ms.SceneModel:
    return ms.build_scene_model(load_scene())


def test_scene_compiles_offline(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_network(*args: object, **kwargs: object) -> None:
        raise AssertionError("building the scene tried to open a network connection")

    monkeypatch.setattr(socket, "socket", no_network)
    monkeypatch.setattr(socket, "create_connection", no_network)
    sm = ms.build_scene_model(load_scene())
    m = sm.model
    assert m.nu == len(ms.ARM_JOINTS) + len(ms.FINGER_JOINTS)
    # 6 arm joints + 3 fingers + the bottle's free joint (7 qpos)
    assert m.nq == 6 + 3 + 7
    assert m.opt.timestep == pytest.approx(ms.TIMESTEP_S)
    assert m.eq_type[sm.grasp_weld] == mujoco.mjtEq.mjEQ_WELD


def test_model_files_come_from_the_installed_package() -> None:
    root = ms.kinova_dir().resolve()
    assert (root / "jaco_arm.xml").is_file()
    assert "dm_control" in root.parts
    assert REPO not in root.parents or ".venv" in root.parts or "site-packages" in root.parts
    # nothing of the arm model lives in the source tree
    src = REPO / "src"
    assert not list(src.rglob("*.stl"))
    assert not list(src.rglob("jaco*.xml"))


def test_arm_servos_and_limits(scene_model: ms.SceneModel) -> None:
    m = scene_model.model
    for name, tmax in zip(ms.ARM_JOINTS, ms.MAX_TORQUE_NM, strict=True):
        act = m.actuator(f"servo_{name}")
        assert act.trnid[0] == m.joint(name).id
        assert act.forcerange[1] == pytest.approx(tmax)
        assert act.gainprm[0] > 0.0  # a position servo: gain kp, bias -kp q - kv qdot
        assert act.biasprm[1] == pytest.approx(-act.gainprm[0])
    # joints 2 and 3 are limited, the others continuous, as on the real arm
    assert np.isfinite(scene_model.joint_lower[1:3]).all()
    assert np.isinf(scene_model.joint_lower[[0, 3, 4, 5]]).all()
    # links, hand and payload are gravity compensated
    for name in ("b_1", "b_2", "b_3", "b_4", "b_5", "b_6", ms.HAND_BODY, ms.BOTTLE_BODY):
        assert m.body_gravcomp[m.body(name).id] == pytest.approx(1.0)


def test_table_cup_and_bottle_follow_the_scene(scene_model: ms.SceneModel) -> None:
    scene = load_scene()
    m = scene_model.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    cup, bottle = scene.object("cup"), scene.object("bottle")
    np.testing.assert_allclose(d.xpos[scene_model.cup_body], cup.pose.position, atol=1e-12)
    np.testing.assert_allclose(d.xpos[scene_model.bottle_body], bottle.pose.position,
                               atol=1e-12)
    top = m.geom("table_top")
    assert top.pos[2] + top.size[2] == pytest.approx(scene.table.top_z_m)
    assert top.size[0] * 2 == pytest.approx(scene.table.size_m[0])
    body = m.geom("bottle_body")
    assert body.size[0] == pytest.approx(bottle.cylinder().radius_m)
    # the bottle spans its height around its centre: base at -h/2, neck top at +h/2
    neck = m.geom("bottle_neck")
    assert neck.pos[2] + neck.size[1] == pytest.approx(0.5 * bottle.cylinder().height_m)
    assert body.pos[2] - body.size[1] == pytest.approx(-0.5 * bottle.cylinder().height_m)
    # the cup is open at its origin and stands on the table
    bottom = m.geom("cup_bottom")
    assert bottom.pos[2] - bottom.size[1] == pytest.approx(-cup.cylinder().height_m)
    walls = [m.geom(f"cup_wall_{i}") for i in range(20)]
    inner = min(math.hypot(w.pos[0], w.pos[1]) - w.size[0] for w in walls)
    assert inner == pytest.approx(cup.cylinder().radius_m, abs=1e-9)


def test_fingers_and_palm_do_not_collide_with_the_bottle(scene_model: ms.SceneModel) -> None:
    m = scene_model.model
    # MuJoCo keeps each excluded body pair as (lower id << 16) + higher id
    excluded = {(int(s) >> 16, int(s) & 0xFFFF) for s in m.exclude_signature}
    b = scene_model.bottle_body
    for name in (ms.HAND_BODY, *ms.FINGER_BODIES):
        h = m.body(name).id
        assert (min(h, b), max(h, b)) in excluded, name
    # ... but the bottle still collides with the table and the cup
    assert (min(b, 0), max(b, 0)) not in excluded
    assert (min(b, scene_model.cup_body), max(b, scene_model.cup_body)) not in excluded
    assert 0.15 < scene_model.finger_angle < 1.35


def test_finger_closure_grows_as_the_bottle_gets_thinner(scene_model: ms.SceneModel) -> None:
    wide = ms.finger_closure_for_radius(scene_model, 0.045)
    thin = ms.finger_closure_for_radius(scene_model, 0.025)
    assert thin > wide


def test_ik_model_is_the_arm_alone() -> None:
    ik_model = ms.build_ik_model()
    assert ik_model.nq == 6 and ik_model.nv == 6
    assert [ik_model.joint(i).name for i in range(6)] == list(ms.ARM_JOINTS)
    ik_model.site(ms.TOOL_SITE)  # raises if missing
