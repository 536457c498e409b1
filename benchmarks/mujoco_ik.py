"""The two IK solvers of the MuJoCo arm compared: tracking error, time per step, joint limits.

    python benchmarks/mujoco_ik.py            # a table
    python benchmarks/mujoco_ik.py --json     # {"dls": {...}, "mink": {...}}

Both solvers make one servo-IK step per control tick (phast.sim.ik) with the same error caps,
joint speed limits, limit margin, weighting and damping. Scenarios:

``reach``
    From the start pose, straight-line paths (3 s at 100 Hz) to five reachable tool poses around
    the table (beside the cup, pouring at 60 and 100 degrees, left, far right), each then held
    for 1 s: the final position and orientation error, and the ticks until the IK is within
    0.1 mm / 0.1 degrees of the held target.
``track``
    The benchmark pour trajectory of ``mujoco_rtf.py`` (0.1 m/s, 30 deg/s, open loop) at 100 Hz
    and 500 Hz, IK only: how far the IK's tool pose is from the moving target (median, 95th
    percentile, max) and the time per step (median, 99th percentile).
``limit``
    A hand-forward target so close to the base that joint 3 would have to pass its limit: the
    largest excursion past a limit (0 = none), the closest approach to one, the remaining error
    and the joint-target chatter over the last 50 ticks.
``sim``
    The whole MuJoCo robot at 100 Hz on the pour trajectory (targets read as absolute): the
    simulated bottle's distance from its moving target, and the waypoints passed in 30 s.
``pour`` (``--pour SEEDS``)
    ``activities/pour.xml`` run by the runtime on the MuJoCo arm (commands read from the
    reported pose, the robot's default), operators ``ideal``, ``joystick`` and ``bci``:
    successful trials out of SEEDS.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from mujoco_rtf import Driver
from phast.geometry import quat_from_axis_angle
from phast.scene import load_scene
from phast.sim import ik
from phast.sim.mujoco_robot import MujocoRobot
from phast.sim.mujoco_scene import HOME_QPOS

REACH = [
    ((0.50, -0.12, 0.25), (1.0, 0.0, 0.0, 0.0)),
    ((0.52, -0.14, 0.24), quat_from_axis_angle((1.0, 0.0, 0.0), math.radians(60.0))),
    ((0.55, -0.12, 0.22), quat_from_axis_angle((1.0, 0.0, 0.0), math.radians(100.0))),
    ((0.45, 0.25, 0.32), quat_from_axis_angle((0.0, 0.0, 1.0), math.radians(20.0))),
    ((0.62, 0.05, 0.18), quat_from_axis_angle((0.0, 1.0, 0.0), math.radians(-20.0))),
]
BEYOND_LIMIT = ((0.40, 0.05, 0.25), (1.0, 0.0, 0.0, 0.0))


def _start(solver: ik.IKSolver) -> np.ndarray:
    w = load_scene().build_world()
    q, _, _ = ik.solve_pose(solver, np.array(HOME_QPOS), np.array(w.ee_pose.position),
                            ik.quat_to_mat(w.ee_pose.quat))
    return q


def reach(solver: ik.IKSolver) -> dict[str, float]:
    dt = 0.01
    q0 = _start(solver)
    worst_p, worst_r, worst_ticks = 0.0, 0.0, 0
    for pos_t, quat_t in REACH:
        pos, rot = np.array(pos_t), ik.quat_to_mat(quat_t)
        q = q0.copy()
        p0, r0 = solver.kin.fk(q)
        rv = ik.rot_error(rot, r0)
        for i in range(300):
            s = (i + 1) / 300
            q = solver.step(q, p0 + s * (pos - p0),
                            ik.quat_to_mat(ik._rotvec_quat(s * rv)) @ r0, dt)
        ticks = None
        for i in range(100):
            q = solver.step(q, pos, rot, dt)
            ep, er = ik.pose_error(solver.kin, q, pos, rot)
            if ticks is None and ep < 1e-4 and er < math.radians(0.1):
                ticks = i + 1
        worst_p, worst_r = max(worst_p, ep), max(worst_r, er)
        worst_ticks = max(worst_ticks, ticks if ticks is not None else 101)
    return {"final_pos_err_mm": round(1e3 * worst_p, 4),
            "final_rot_err_deg": round(math.degrees(worst_r), 4),
            "ticks_to_0.1mm": worst_ticks}


def track(solver: ik.IKSolver, rate: float, seconds: float = 30.0) -> dict[str, float]:
    dt = 1.0 / rate
    world = load_scene().build_world()
    driver = Driver(world, dt)
    q = _start(solver)
    errs, times = [], []
    clock = time.perf_counter
    for _ in range(round(seconds * rate)):
        _, cmd = driver.next_command()
        pos, rot = np.array(cmd.position), ik.quat_to_mat(cmd.quat)
        t0 = clock()
        q = solver.step(q, pos, rot, dt)
        times.append(clock() - t0)
        errs.append(ik.pose_error(solver.kin, q, pos, rot)[0])
        # the IK's tool pose stands in for the arm: the next target follows the trajectory
    e = np.array(errs) * 1e3
    t = np.array(times) * 1e6
    return {"median_err_mm": round(float(np.median(e)), 3),
            "p95_err_mm": round(float(np.percentile(e, 95)), 3),
            "max_err_mm": round(float(e.max()), 2),
            "median_step_us": round(float(np.median(t)), 1),
            "p99_step_us": round(float(np.percentile(t, 99)), 1)}


def limit(solver: ik.IKSolver) -> dict[str, float]:
    kin = solver.kin
    s = ik.run_scenario(solver, _start(solver),
                        [(np.array(BEYOND_LIMIT[0]), ik.quat_to_mat(BEYOND_LIMIT[1]))] * 500,
                        0.01, "limit", settle_steps=100)
    del kin
    return {"max_violation_rad": round(s.max_limit_violation_rad, 6),
            "min_margin_rad": round(s.min_limit_margin_rad, 4),
            "final_pos_err_mm": round(s.final_pos_err_mm, 2),
            "final_rot_err_deg": round(s.final_rot_err_deg, 2),
            "chatter_rad": round(s.chatter_rad, 6)}


def sim(name: str) -> dict[str, float]:
    world = load_scene().build_world()
    robot = MujocoRobot(ik=name, commands="absolute")
    robot.connect(world)
    driver = Driver(world, 0.01)
    errs = []
    for _ in range(3000):
        target, cmd = driver.next_command()
        robot.command(cmd)
        robot.step(0.01)
        errs.append(math.dist(world.pose_of("bottle").position, target.position))
    robot.close()
    e = np.array(errs) * 1e3
    return {"median_err_mm": round(float(np.median(e)), 3),
            "p95_err_mm": round(float(np.percentile(e, 95)), 2),
            "max_err_mm": round(float(e.max()), 1),
            "waypoints_30s": driver.reached}


def pour(name: str, seeds: int, rate: float = 100.0) -> dict[str, object]:
    """``activities/pour.xml`` through the runtime on the MuJoCo arm: successes per operator."""
    from pathlib import Path

    from phast.baselines import load_controller
    from phast.runtime import TrialConfig, run_trial

    tree = load_controller(str(Path(__file__).resolve().parents[1] / "activities" / "pour.xml"))
    scene = load_scene()
    out: dict[str, object] = {}
    for op in ("ideal", "joystick", "bci"):
        results = [run_trial(TrialConfig(controller=tree, scene=scene, operator=op, seed=s,
                                         rate_hz=rate, robot=MujocoRobot(scene, ik=name)))
                   for s in range(seeds)]
        out[op] = f"{sum(r.success for r in results)}/{seeds}"
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--no-sim", action="store_true", help="skip the full-simulation scenario")
    ap.add_argument("--pour", type=int, default=0, metavar="SEEDS",
                    help="also run the pour tree through the runtime for SEEDS seeds per operator")
    args = ap.parse_args(argv)
    kin = ik.ArmKinematics()
    results: dict[str, dict[str, object]] = {}
    for name in ("dls", "mink"):
        solver = ik.make_ik(name, kin)
        r: dict[str, object] = {"reach": reach(solver), "track@100Hz": track(solver, 100.0),
                                "track@500Hz": track(solver, 500.0), "limit": limit(solver)}
        if not args.no_sim:
            r["sim@100Hz"] = sim(name)
        if args.pour:
            r["pour@100Hz"] = pour(name, args.pour)
        results[name] = r
    if args.json:
        print(json.dumps(results))
        return 0
    for scenario in results["dls"]:
        print(scenario)
        for key in results["dls"][scenario]:  # type: ignore[union-attr]
            a = results["dls"][scenario][key]  # type: ignore[index]
            b = results["mink"][scenario][key]  # type: ignore[index]
            print(f"  {key:<28} dls {a!s:>10}   mink {b!s:>10}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
