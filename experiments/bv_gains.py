"""The classical BV's gain search: how its fixed gains were chosen, and what caution costs.

Not part of the package. ``bvq.controllers.classical_bv`` says its gains were tuned by grid
search on *training* layouts, never on the evaluation range, so that every learned BV is
compared with a baseline as strong as we could make it. This reruns such a search: each gain
set drives the same training layouts (seed = layout), ranked by success, then by contacts per
episode. The shipped gains are marked ``*``.

It also shows the trade-off a learned layer would have to beat: a stronger or longer-reaching
reflex collides far less and reaches fewer goals (docs/training.md).

Run from the repository root (54 gain sets x 200 layouts take about 4 minutes on 2 workers)::

    python experiments/bv_gains.py --layouts 200 --first 5000000
"""

from __future__ import annotations

import argparse
import itertools
from multiprocessing import Pool

import numpy as np

from bvq.controllers.classical_bv import BVGains, ClassicalBV
from bvq.controllers.episode import run_episode
from bvq.learn import layouts
from dataclasses import replace as _replace  # noqa: E402

from bvq.robot import DEFAULT as DEFAULT_ROBOT  # noqa: E402
from bvq.sim.config import load_config

#: the world these trials ran in before the robot profile: the true bearing, and the episode over
#: at the first tick inside the 0.2 m goal zone (no odometry, no closest-approach stop)
ENTRY_CFG = _replace(load_config("static"), bearing="true")
ENTRY_ROBOT = _replace(DEFAULT_ROBOT, goal=_replace(DEFAULT_ROBOT.goal, stop_mm=DEFAULT_ROBOT.goal.radius_mm))
from bvq.sim.world import World

GRID = {"base": (0.5, 0.8, 1.0), "k_inh": (1.8, 2.6, 3.6), "k_goal": (0.05, 0.1, 0.2), "range_mm": (600, 800)}


def job(args: tuple[BVGains, int, int]) -> tuple[BVGains, list]:
    gains, first, n = args
    world = World(ENTRY_CFG, robot=ENTRY_ROBOT)
    bv = ClassicalBV(gains)
    seeds = [layouts.train_layout(first + i) for i in range(n)]
    return gains, [run_episode(world, bv, seed=s, layout_seed=s) for s in seeds]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layouts", type=int, default=40, help="training layouts per gain set")
    ap.add_argument("--first", type=int, default=0, help="first training layout seed")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    if a.first < 0 or a.layouts < 1 or a.first + a.layouts > layouts.EVAL_BASE:
        ap.error(f"layouts must lie in the training range [0, {layouts.EVAL_BASE})")
    grid = [BVGains(**dict(zip(GRID, v))) for v in itertools.product(*GRID.values())]
    with Pool(a.jobs) as pool:
        rows = pool.map(job, [(g, a.first, a.layouts) for g in grid])
    scored = []
    for g, res in rows:
        ok = [r.time_s for r in res if r.success]
        scored.append((-len(ok), float(np.mean([r.collisions for r in res])), g, np.mean(ok) if ok else float("nan")))
    print("base | k_inh | k_goal | range mm | success | contacts/ep | time to goal s")
    for neg_ok, contacts, g, t in sorted(scored, key=lambda s: s[:2]):
        mark = " *" if g == BVGains() else ""
        print(f"{g.base} | {g.k_inh} | {g.k_goal} | {g.range_mm} | {-neg_ok}/{a.layouts} | {contacts:.3f} | "
              f"{t:.1f}{mark}")


if __name__ == "__main__":
    main()
