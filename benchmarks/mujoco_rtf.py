"""Real-time factor of the MuJoCo JACO simulation with IK, at 100 Hz and 500 Hz control.

    python benchmarks/mujoco_rtf.py                  # a table
    python benchmarks/mujoco_rtf.py --json           # {"dls@500Hz": {...}, ...}
    python benchmarks/mujoco_rtf.py --ik dls --rate 500 --seconds 20
    python benchmarks/mujoco_rtf.py --particles 40   # also: the bottle filled with spheres
    python benchmarks/mujoco_rtf.py --breakdown      # also: where a tick's time goes

Workload: the default scene; the bottle is driven along waypoints at 0.1 m/s and 30 deg/s:
from the start to beside the cup, tilt to 100 degrees, back upright, back to the start,
repeated for ``--seconds`` of simulated time, each target a bounded step from the previous
one (a smooth trajectory, read by the robot as absolute targets). ``max_tracking_mm`` is the
largest distance between the simulated bottle and its target; ``waypoints_reached`` counts the
waypoints passed. (How the arm does in the runtime's closed loop: ``mujoco_ik.py --pour``.)

Only the robot's ``command`` + ``step`` are timed (IK, servo reference, physics sub-steps at
2 ms, checks, world update); ``rtf`` = simulated seconds per wall second. Target: ``rtf >= 30``
at 500 Hz with the DLS IK.

``--breakdown`` runs each configuration once more with a timer around each part of the tick
and adds ``breakdown_us``, microseconds per tick: ``command`` (validating and reading the
pose command), ``ik`` (the IK step, MuJoCo's kinematics and Jacobian included), ``physics``
(``mj_step``), ``reference`` (the servo reference), ``world`` (writing the measured pose into
the world), ``checks`` (the simulation's health), each less what its timer reads for an empty
call, and ``other``: the untimed run's mean tick less those parts (the servo inputs, the rest
of ``step``; the two runs' noise lands here too).

``--particles N`` measures the alternative to the kinematic liquid model: N free spheres
(radius 6 mm, water density) inside a hollow bottle welded to the hand, colliding with the
bottle's walls, the cup and the table. Reported as ``IK@RATE+N``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any

import mujoco
import numpy as np

from phast.geometry import (
    Pose,
    pose_step_toward,
    quat_from_axis_angle,
    quat_mul,
)
from phast.scene import load_scene
from phast.sim import mujoco_scene as ms
from phast.sim.mujoco_robot import MujocoRobot
from phast.world import World

TARGET_RTF_500 = 30.0
SPEED_M_S = 0.1
RATE_DEG_S = 30.0


def pour_waypoints(world: World) -> list[Pose]:
    """Start → beside the cup → tilted 100° toward it → upright → start."""
    start = world.pose_of("bottle")
    cup = world.pose_of("cup").position
    beside = Pose((cup[0] - 0.02, cup[1] + 0.12, cup[2] + 0.14), start.quat)
    tilted = Pose(beside.position,
                  quat_mul(quat_from_axis_angle((1.0, 0.0, 0.0), math.radians(100.0)),
                           start.quat))
    return [beside, tilted, beside, start]


class Driver:
    """Bottle targets along the waypoints at 0.1 m/s and 30 deg/s: each a bounded step from the
    previous target, a smooth trajectory the arm follows — the same workload at every rate."""

    def __init__(self, world: World, dt: float) -> None:
        self.world = world
        self.waypoints = pour_waypoints(world)
        self.target = world.pose_of("bottle")
        self.i = 0
        self.reached = 0
        self.max_m = SPEED_M_S * dt
        self.max_rad = math.radians(RATE_DEG_S) * dt

    def next_command(self) -> tuple[Pose, Pose]:
        """(bottle target, end-effector command) for this tick."""
        cur = self.target
        goal = self.waypoints[self.i]
        if (math.dist(cur.position, goal.position) < 2e-3
                and 2.0 * math.acos(min(1.0, abs(sum(a * b for a, b in
                                                     zip(cur.quat, goal.quat, strict=True)))))
                < math.radians(1.0)):
            self.i = (self.i + 1) % len(self.waypoints)
            self.reached += 1
            goal = self.waypoints[self.i]
        self.target = pose_step_toward(cur, goal, self.max_m, self.max_rad)
        return self.target, self.world.ee_command_for(self.target)


def add_particles(spec: mujoco.MjSpec, n: int, start: tuple[float, float, float],
                  radius: float = 0.006) -> None:
    """N water spheres inside a hollow bottle: the MuJoCo-particle liquid alternative.

    The bottle's solid cylinder is made a thin-walled container (side walls of boxes, a
    bottom disc) open at the top; the spheres are free bodies (top-level, as MuJoCo requires
    of free joints) packed inside it around the bottle's upright start position ``start``.
    """
    bottle = spec.body(ms.BOTTLE_BODY)
    for name in ("bottle_body", "bottle_shoulder", "bottle_neck"):
        g = spec.geom(name)
        g.contype = 0
        g.conaffinity = 0
    body_geom = spec.geom("bottle_body")
    r_out = float(body_geom.size[0])
    half = float(body_geom.size[1])
    zc = float(body_geom.pos[2])
    wall = 0.003
    segs = 12
    for i in range(segs):
        a = 2.0 * math.pi * i / segs
        bottle.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, contype=2, conaffinity=2,
                        pos=[(r_out - 0.5 * wall) * math.cos(a),
                             (r_out - 0.5 * wall) * math.sin(a), zc],
                        quat=[math.cos(0.5 * a), 0.0, 0.0, math.sin(0.5 * a)],
                        size=[0.5 * wall, r_out * math.tan(math.pi / segs) + 0.001, half],
                        rgba=[0, 0, 0, 0], mass=0.0)
    bottle.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, contype=2, conaffinity=2,
                    pos=[0.0, 0.0, zc - half + 0.5 * wall], size=[r_out, 0.5 * wall],
                    rgba=[0, 0, 0, 0], mass=0.0)
    inner = r_out - wall - radius
    per_layer = max(1, int((2 * math.pi * 0.6 * inner) // (2.2 * radius)) + 1)
    mass = 1000.0 * 4.0 / 3.0 * math.pi * radius**3
    # rough packing: rings of spheres, layer by layer from the bottom
    for k in range(n):
        layer, j = divmod(k, per_layer)
        a = 2.0 * math.pi * j / per_layer + 0.5 * layer
        rr = 0.6 * inner if j % 2 == 0 else 0.2 * inner
        pos = [rr * math.cos(a), rr * math.sin(a), zc - half + wall + radius * (1.2 + 2.2 * layer)]
        b = spec.worldbody.add_body(name=f"drop_{k}",
                                    pos=[start[0] + pos[0], start[1] + pos[1], start[2] + pos[2]])
        b.add_freejoint()
        # spheres: contype 2 collides with the walls (2), conaffinity 3 lets table/cup (1) hit them
        b.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], mass=mass,
                   contype=2, conaffinity=3, condim=1, rgba=[0.2, 0.45, 0.95, 1.0],
                   solref=[0.004, 1.0])


class ParticleRobot(MujocoRobot):
    """The MuJoCo robot with N particle spheres in the bottle (benchmark only)."""

    def __init__(self, n: int, ik: str, commands: str) -> None:
        self._n_particles = n
        orig = ms.build_spec

        def build_spec_with_particles(scene):  # type: ignore[no-untyped-def]
            spec = orig(scene)
            add_particles(spec, n, scene.bottle.position_m)
            return spec

        ms.build_spec = build_spec_with_particles
        try:
            super().__init__(ik=ik, commands=commands)
        finally:
            ms.build_spec = orig


class TickParts:
    """Wall time per part of the robot's tick: timers wrapped around the parts (benchmark
    only; :meth:`remove` undoes it)."""

    def __init__(self, robot: MujocoRobot) -> None:
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self._undo: list[tuple[object, str, object, bool]] = []
        self._wrap(robot, "command", "command")
        self._wrap(robot.ik, "step", "ik")
        self._wrap(robot.ik, "delta", "ik")
        self._wrap(robot.reference, "advance_along", "reference")
        self._wrap(robot, "_write_world", "world")
        self._wrap(robot, "_check", "checks")
        self._wrap(mujoco, "mj_step", "physics", module=True)
        self.timer_s = self._timer_cost()

    def _wrap(self, owner: object, attr: str, part: str, module: bool = False) -> None:
        fn = getattr(owner, attr)
        clock = time.perf_counter
        seconds, calls = self.seconds, self.calls
        seconds.setdefault(part, 0.0)
        calls.setdefault(part, 0)

        def timed(*args, **kwargs):  # type: ignore[no-untyped-def]
            t0 = clock()
            out = fn(*args, **kwargs)
            seconds[part] += clock() - t0
            calls[part] += 1
            return out

        self._undo.append((owner, attr, fn, module))
        setattr(owner, attr, timed)

    def _timer_cost(self) -> float:
        """Seconds a timer reads for a call that does nothing (taken off every part)."""
        probe = type("Probe", (), {"noop": lambda self, a, b: None})()
        self._wrap(probe, "noop", "_probe")
        n = 20000
        for _ in range(n):
            probe.noop(1, 2)
        cost = self.seconds["_probe"] / n
        for d in (self.seconds, self.calls):
            del d["_probe"]
        self._undo.pop()
        return cost

    def remove(self) -> None:
        for owner, attr, fn, module in reversed(self._undo):
            if module:
                setattr(owner, attr, fn)
            else:
                delattr(owner, attr)     # the instance attribute shadowed the method
        self._undo.clear()

    def per_tick_us(self, ticks: int) -> dict[str, float]:
        """Microseconds per tick for each part, the timer's own reading taken off."""
        return {part: round(1e6 * (s - self.calls[part] * self.timer_s) / ticks, 2)
                for part, s in self.seconds.items()}


def run(ik: str, rate_hz: float, seconds: float, particles: int = 0,
        breakdown: bool = False) -> dict[str, Any]:
    scene = load_scene()
    world = scene.build_world()
    robot = (ParticleRobot(particles, ik, "absolute") if particles
             else MujocoRobot(scene, ik=ik, commands="absolute"))
    robot.connect(world)
    parts = TickParts(robot) if breakdown else None
    dt = 1.0 / rate_hz
    driver = Driver(world, dt)
    ticks = round(seconds * rate_hz)
    clock = time.perf_counter
    busy = 0.0
    laps = [0.0] * ticks
    track = 0.0
    for i in range(ticks):
        target, cmd = driver.next_command()
        t0 = clock()
        robot.command(cmd)
        robot.step(dt)
        lap = clock() - t0
        laps[i] = lap
        busy += lap
        track = max(track, math.dist(world.pose_of("bottle").position, target.position))
    sim_s = robot.time_s
    out: dict[str, Any] = {
        "rtf": round(sim_s / busy, 2),
        "sim_s": round(sim_s, 3),
        "wall_s": round(busy, 3),
        "median_tick_us": round(1e6 * float(np.median(laps)), 1),
        "p99_tick_us": round(1e6 * float(np.percentile(laps, 99)), 1),
        "ticks": ticks,
        "waypoints_reached": driver.reached,
        "max_tracking_mm": round(1e3 * track, 2),
    }
    if particles:
        out["particles"] = particles
        out["particles_in_bottle"] = _particles_in_bottle(robot, particles)
    if parts is not None:
        parts.remove()
        out = {"breakdown_us": parts.per_tick_us(ticks)}
    robot.close()
    return out


def _particles_in_bottle(robot: MujocoRobot, n: int) -> int:
    m, d = robot.model, robot.data
    b = robot.sm.bottle_body
    rot = d.xmat[b].reshape(3, 3)
    h = 0.5 * load_scene().bottle.height_m
    inside = 0
    for k in range(n):
        rel = rot.T @ (d.xpos[m.body(f"drop_{k}").id] - d.xpos[b])
        if math.hypot(rel[0], rel[1]) < 0.04 and -h <= rel[2] <= h:
            inside += 1
    return inside


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ik", default="dls,mink", help="comma-separated: dls, mink")
    ap.add_argument("--rate", default="100,500", help="comma-separated control rates, Hz")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--particles", type=int, default=0,
                    help="also run with N particle spheres in the bottle")
    ap.add_argument("--breakdown", action="store_true",
                    help="also time each part of the tick (a second run per configuration)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    results: dict[str, dict[str, Any]] = {}
    for ik in [s.strip() for s in args.ik.split(",") if s.strip()]:
        for rate in [float(s) for s in args.rate.split(",") if s.strip()]:
            key = f"{ik}@{rate:g}Hz"
            results[key] = run(ik, rate, args.seconds)
            if args.breakdown:
                # ``other``: the mean tick of the untimed run less the timed parts
                r = results[key]
                parts = run(ik, rate, args.seconds, breakdown=True)["breakdown_us"]
                parts["other"] = round(1e6 * r["wall_s"] / r["ticks"] - sum(parts.values()), 2)
                r["breakdown_us"] = parts
            if args.particles:
                results[f"{key}+{args.particles}"] = run(ik, rate, args.seconds, args.particles)
    if args.json:
        print(json.dumps(results))
    else:
        print(f"{'run':<20} {'RTF':>7} {'median tick':>12} {'p99 tick':>10} {'sim s':>7} "
              f"{'waypoints':>9} {'max err':>8}")
        for key, r in results.items():
            flag = ""
            if key == "dls@500Hz" and r["rtf"] < TARGET_RTF_500:
                flag = f"  below target {TARGET_RTF_500:g}x"
            print(f"{key:<20} {r['rtf']:>6.1f}x {r['median_tick_us']:>10.0f}us "
                  f"{r['p99_tick_us']:>8.0f}us {r['sim_s']:>7.1f} {r['waypoints_reached']:>9} "
                  f"{r['max_tracking_mm']:>6.1f}mm{flag}")
            if "breakdown_us" in r:
                print("    per tick: " + ", ".join(f"{part} {us:.1f}us"
                                                   for part, us in r["breakdown_us"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
