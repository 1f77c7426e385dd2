"""Simulator speed: steps/s with the Q-BV controller in the loop, and against IR-SIM.

    python benchmarks/bench_sim.py [--steps 200000] [--scenario static] [--no-irsim]

Q-BV controller = a random int8 Q-table (fixed seed) decided through the integer pipeline on
every 20 ms tick: ``world.sense()`` -> ``reference.encode`` -> argmax (lowest index on ties) ->
PWM duty -> ``world.step``. Episodes are reset (new seed, same layout) at the goal or at
``max_steps``, as training does; reset time is included. One process, one core.

Rates are steps per second of this process's CPU time (``time.process_time``), which is what
one core delivers even when other jobs share the machine; the wall-clock rate and the load
average are printed alongside so a loaded run is visible as such.

IR-SIM (``pip install ir-sim``) runs the same layout (walls, rectangles, start, goal) with a
differential-drive circle robot of the same radius carrying a 2-beam 2D lidar (30 deg apart,
1.5 m), also at dt = 20 ms, driven by the same kind of controller (random table on a binned
min-range and goal bearing). Its figure is steps/s of ``env.step``; we print our ratio to it.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from dataclasses import replace  # noqa: E402

from bvq.pipeline import reference  # noqa: E402
from bvq.robot import DEFAULT as DEFAULT_ROBOT  # noqa: E402
from bvq.robot import RobotProfile  # noqa: E402
from bvq.sim import World, load_config  # noqa: E402


def random_q(n_states: int, n_actions: int, seed: int = 0) -> list[list[int]]:
    rng = np.random.default_rng(seed)
    return rng.integers(-128, 128, size=(n_states, n_actions)).tolist()


def run_qbv(scenario: str, steps: int, layout_seed: int = 0, robot: RobotProfile = DEFAULT_ROBOT) -> dict:
    world = World(load_config(scenario), robot=robot)
    p = world.pipeline
    q = random_q(p.n_states, p.n_actions)
    pwm = float(p.target.pwm_max)
    encode, argmax, duty = reference.encode, reference.argmax, reference.duty
    max_steps = world.cfg.max_steps
    episodes = 0
    done = 0
    t0, c0 = time.perf_counter(), time.process_time()
    while done < steps:
        s = world.reset(episodes, layout_seed)
        episodes += 1
        step, sense = world.step, world.sense
        for _ in range(max_steps):
            a = argmax(q[encode(p, s.mm_left, s.mm_right, s.bearing, s.flags)])
            dl, dr = duty(p, a, s.mm_left, s.mm_right, s.bearing)
            tick = step(dl / pwm, dr / pwm)
            s = sense()
            done += 1
            if tick.reached or done >= steps:
                break
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"steps": done, "seconds": dt, "cpu_s": cpu, "steps_per_s": done / cpu, "wall_steps_per_s": done / dt, "episodes": episodes}


def run_raw(scenario: str, steps: int, robot: RobotProfile = DEFAULT_ROBOT) -> dict:
    """World.step alone with constant wheel commands (the simulator's own ceiling)."""
    world = World(load_config(scenario), robot=robot)
    world.reset(0)
    t0, c0 = time.perf_counter(), time.process_time()
    step = world.step
    for i in range(steps):
        step(0.8, 0.5)
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"steps": steps, "seconds": dt, "cpu_s": cpu, "steps_per_s": steps / cpu, "wall_steps_per_s": steps / dt}


def _irsim_yaml(world: World) -> str:
    lay, cfg, robot = world.layout, world.cfg, world.robot
    w, h = lay.size
    sx, sy, sth = lay.start
    gx, gy = lay.goal
    lines = [
        "world:",
        f"  height: {h}",
        f"  width: {w}",
        f"  step_time: {cfg.dt_s}",
        f"  sample_time: {cfg.dt_s}",
        "  offset: [0, 0]",
        "  collision_mode: 'stop'",
        "  control_mode: 'auto'",
        "robot:",
        "  - kinematics: {name: 'diff'}",
        f"    shape: {{name: 'circle', radius: {robot.radius_m}}}",
        f"    state: [{sx}, {sy}, {sth}]",
        f"    goal: [{gx}, {gy}, 0]",
        f"    vel_max: [{robot.drive.max_speed_mps}, 4.0]",
        "    sensors:",
        "      - name: 'lidar2d'",
        "        range_min: 0",
        f"        range_max: {cfg.sensor.max_range_m}",
        f"        angle_range: {math.radians(robot.sensors.left.look_deg - robot.sensors.right.look_deg)}",
        "        number: 2",
        "obstacle:",
        f"  - shape: {{name: 'linestring', vertices: [[0, 0], [{w}, 0], [{w}, {h}], [0, {h}], [0, 0]]}}",
        "    state: [0, 0, 0]",
    ]
    for x0, y0, x1, y1 in lay.rects:
        lines += [
            f"  - shape: {{name: 'rectangle', length: {x1 - x0}, width: {y1 - y0}}}",
            f"    state: [{(x0 + x1) / 2}, {(y0 + y1) / 2}, 0]",
        ]
    return "\n".join(lines) + "\n"


def run_irsim(world: World, steps: int) -> dict:
    import logging

    import irsim

    logging.disable(logging.WARNING)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "bvq_world.yaml")
        with open(path, "w") as fh:
            fh.write(_irsim_yaml(world))
        env = irsim.make(path, display=False, disable_all_plot=True, log_level="ERROR")
    q = random_q(40, 4)
    acts = [(0.8, 0.8), (0.5, 0.8), (0.8, 0.5), (0.3, 0.8)]
    vmax, wb = world.robot.drive.max_speed_mps, world.robot.drive.wheelbase_mm / 1000.0
    gx, gy = world.layout.goal
    t0, c0 = time.perf_counter(), time.process_time()
    done = 0
    while done < steps:
        env.reset()
        for _ in range(world.cfg.max_steps):
            scan = env.get_lidar_scan()
            d = min(scan["ranges"]) if scan and len(scan["ranges"]) else 1.5
            st = env.robot.state
            x, y, th = float(st[0, 0]), float(st[1, 0]), float(st[2, 0])
            rel = math.atan2(gy - y, gx - x) - th
            b = int(math.floor(rel * 65536 / (2 * math.pi) + 0.5)) & 0xFFFF
            s = min(4, int(d * 10)) * 8 + reference.bearing_bin(8, b)
            a = reference.argmax(q[s])
            l, r = acts[a]
            v = 0.5 * (l + r) * vmax
            w = (r - l) * vmax / wb
            env.step(np.array([[v], [w]]))
            done += 1
            if env.done() or done >= steps:
                break
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"steps": done, "seconds": dt, "cpu_s": cpu, "steps_per_s": done / cpu, "wall_steps_per_s": done / dt, "version": irsim.__version__}


def run_train(scenario: str, episodes: int) -> None:
    """Wall and CPU time of the real trainer (``bvq train``'s code path, no files written)."""
    from bvq.learn.train import train_policy

    t0, c0 = time.perf_counter(), time.process_time()
    policy, result, variant = train_policy(scenario, episodes, 0, None, None)
    dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    ticks = sum(row.steps for row in result.log)
    print(
        f"bvq train --scenario {scenario} --episodes {episodes} --seed 0 (variant {variant.name}): "
        f"{dt:.0f} s wall, {cpu:.0f} s CPU, {ticks:,} ticks ({ticks / cpu:,.0f} ticks per CPU s)"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--irsim-steps", type=int, default=5_000)
    ap.add_argument("--scenario", default="static")
    ap.add_argument("--no-irsim", action="store_true")
    ap.add_argument("--repeat", type=int, default=1, metavar="N",
                    help="run each loop N times and report the fastest (this VM varies by +-20%% run to run)")
    ap.add_argument("--cone", type=int, metavar="RAYS", default=0,
                    help="also run the Q-BV loop with the shipped robot's sensors as cones of RAYS rays over 30 deg")
    ap.add_argument(
        "--train",
        type=int,
        default=0,
        metavar="EPISODES",
        help="also time `bvq train` (default variant, seed 0) for this many episodes, e.g. 5000",
    )
    args = ap.parse_args(argv)

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"python {platform.python_version()} on {platform.machine()}, {os.cpu_count()} cpus, "
        f"load average {load:.1f}; one process; rates per CPU second (wall-clock rate in brackets)"
    )
    def best(run, *a, **k):
        return max((run(*a, **k) for _ in range(max(1, args.repeat))), key=lambda r: r["steps_per_s"])

    raw = best(run_raw, args.scenario, args.steps)
    print(f"world.step alone        [{args.scenario}]: {raw['steps_per_s']:10,.0f} steps/s [{raw['wall_steps_per_s']:,.0f}]")
    res = {}
    for sc in dict.fromkeys([args.scenario, "static", "dynamic", "noisy"]):
        res[sc] = best(run_qbv, sc, args.steps)
        r = res[sc]
        print(
            f"Q-BV controller in loop [{sc}]: {r['steps_per_s']:10,.0f} steps/s [{r['wall_steps_per_s']:,.0f}] "
            f"({r['steps']:,} steps, {r['episodes']} episodes, {r['cpu_s']:.2f} s CPU)"
        )
    if args.cone:
        coned = replace(DEFAULT_ROBOT, sensors=replace(DEFAULT_ROBOT.sensors, beam="cone", cone_rays=args.cone))
        c = best(run_qbv, args.scenario, args.steps, robot=coned)
        print(f"Q-BV controller in loop [{args.scenario}, {args.cone}-ray 30 deg cones]: {c['steps_per_s']:10,.0f} steps/s "
              f"[{c['wall_steps_per_s']:,.0f}] ({c['steps_per_s'] / res[args.scenario]['steps_per_s']:.2f}x the ray's)")
    ours = res[args.scenario]["steps_per_s"]
    cfg = load_config(args.scenario)
    worst = cfg.max_steps * 5000 / min(r["steps_per_s"] for r in res.values())
    worst_wall = cfg.max_steps * 5000 / min(r["wall_steps_per_s"] for r in res.values())
    print(
        f"5,000 episodes at the {cfg.max_steps}-step cap (worst case): {worst:.0f} s CPU "
        f"[{worst_wall:.0f} s wall at this load] of simulation and control"
    )
    if args.train:
        run_train(args.scenario, args.train)
    if args.no_irsim:
        return 0
    try:
        w = World(cfg)
        w.reset(0, 0)
        ir = run_irsim(w, args.irsim_steps)
    except Exception as e:  # noqa: BLE001 - report and carry on: IR-SIM is optional
        print(f"IR-SIM: could not run ({type(e).__name__}: {e}); no ratio")
        return 0
    print(
        f"IR-SIM {ir['version']} 2-beam lidar, same layout: {ir['steps_per_s']:10,.0f} steps/s "
        f"[{ir['wall_steps_per_s']:,.0f}] ({ir['steps']:,} steps)"
    )
    print(f"ratio bvq / IR-SIM: {ours / ir['steps_per_s']:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
