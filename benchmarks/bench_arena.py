"""Arena speed: robot-steps per CPU second with 8 robots against 1, measured in one run.

    python benchmarks/bench_arena.py [--steps 100000] [--scenario static] [--robots 8] [--repeat 3]

Each robot decides every 20 ms tick through the integer pipeline with a random int8 Q-table (a
fixed seed), as ``bench_sim.py``'s Q-BV loop: ``sense`` -> ``reference.encode`` -> argmax ->
duty; all robots then tick together (``Arena.step``). A robot-step is one tick of one robot that
is still out: a robot that is in (arrived or capped) stands still and is not counted, though it
still costs its tick. Episodes restart (new seed, the same layout) when every robot is in. The
one-robot figure is the same loop over a one-robot arena, so the ratio compares like with like.
Rates are per CPU second of this process (``time.process_time``); with ``--repeat`` the 1- and
N-robot loops alternate and the fastest of each is kept (this VM varies run to run).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from bench_sim import random_q  # noqa: E402

from bvq.pipeline import reference  # noqa: E402
from bvq.sim.arena import Arena, arena_scenario  # noqa: E402


def run(scenario: str, robots: int, steps: int, layout_seed: int = 0) -> dict:
    cfg, spec = arena_scenario(scenario, robots)
    arena = Arena(cfg, spec)
    p = arena.worlds[0].pipeline
    q = random_q(p.n_states, p.n_actions)
    pwm = float(p.target.pwm_max)
    encode, argmax, duty = reference.encode, reference.argmax, reference.duty
    worlds = arena.worlds
    done = episodes = 0
    stop = (0.0, 0.0)
    c0 = time.process_time()
    while done < steps:
        sens = arena.reset(episodes, layout_seed)
        episodes += 1
        out = [not w.reached for w in worlds]
        while any(out) and done < steps:
            duties = []
            for k, s in enumerate(sens):
                if out[k]:
                    a = argmax(q[encode(p, s.mm_left, s.mm_right, s.bearing, s.flags)])
                    dl, dr = duty(p, a, s.mm_left, s.mm_right, s.bearing)
                    duties.append((dl / pwm, dr / pwm))
                else:
                    duties.append(stop)
            arena.step(duties)
            sens = arena.sense()
            done += sum(out)
            out = [o and not w.reached and w.steps < w.max_steps for o, w in zip(out, worlds)]
    cpu = time.process_time() - c0
    return {"robot_steps": done, "cpu_s": cpu, "rate": done / cpu, "episodes": episodes,
            "contacts": sum(arena.robot_contacts)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000, help="robot-steps per loop")
    ap.add_argument("--scenario", default="static", help="swap, crossing or a world scenario (its maze)")
    ap.add_argument("--robots", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=3, metavar="N")
    args = ap.parse_args(argv)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"python {platform.python_version()} on {platform.machine()}, {os.cpu_count()} cpus, load average "
          f"{load:.1f}; one process; robot-steps per CPU second, scenario {args.scenario}")
    best: dict[int, dict] = {}
    for _ in range(max(1, args.repeat)):
        for n in (1, args.robots):
            r = run(args.scenario, n, args.steps)
            if n not in best or r["rate"] > best[n]["rate"]:
                best[n] = r
    for n, r in best.items():
        print(f"{n} robot{'s' if n > 1 else ' '} in one arena: {r['rate']:10,.0f} robot-steps/s "
              f"({r['robot_steps']:,} robot-steps, {r['episodes']} episodes, {r['cpu_s']:.2f} s CPU)")
    print(f"ratio {args.robots} robots / 1 robot: {best[args.robots]['rate'] / best[1]['rate']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
