"""Why the envelope's hard robots miss 95 % (issue 21 item 2): how each exported controller's
episodes end, and how far its board's odometry has drifted by the end for each number of contacts.

Not part of the package. Runs every robot's exported policy (an envelope study's
``policies/<robot>.json``: the learned gate, or the tuned BV as a zero table) on ``--trials``
unseen static layouts (eval seed 21, the study's test block), the board's odometry, and draws
docs/envelope_limits.png: left, per robot, the share of episodes that reach the goal, that stop
outside the zone (the board sure it arrived, truly more than 200 mm away) and that time out;
right, the board's mean position error at the end against the episode's contacts. Run from the
repository root (14 robots x 200 layouts: about 2 minutes on 2 workers)::

    python experiments/envelope_limits.py --study envelope/ --trials 200 -o docs/envelope_limits.png

``--odometry`` asks what better odometry would buy the same controllers (no figure, the table
only): ``gyro`` replaces the board's heading by the true one after every step (an ideal gyro; the
distance still from the encoders or the duties), ``true`` gives the controller the true bearing
and arrival (perfect odometry: the simulator's ``bearing = "true"``).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from bvq import atomic
from bvq.controllers.episode import run_episode
from bvq.experiments.figures import new_figure, png_bytes
from bvq.experiments.registry import controller_in_world
from bvq.pipeline.odometry import TURN, Odometry
from bvq.learn import layouts
from bvq.pipeline import policy as pf
from bvq.robot import from_dict
from bvq.sim.config import load_config

EVAL_SEED = 21  # the envelope study's test block (bvq.experiments.fit.TEST_SEED)
MAX_CONTACTS = 4  # the right panel's last point holds this many contacts or more


class GyroOdometry(Odometry):
    """The board's odometry with its heading, after each step, the true one since the start (an
    ideal gyro); ``world`` is the simulated robot it rides on."""

    def step(self, a: int, b: int) -> None:
        super().step(a, b)
        turned = (self.world._th - self.world._start[2]) / (2.0 * math.pi)
        self.th = int(math.floor(turned * TURN + 0.5)) % TURN


def with_gyro(world) -> None:
    odo = GyroOdometry(world.board.odo.p)
    odo.world = world
    world.board.odo = odo


def run_robot(job: tuple[str, int, str]) -> dict:
    """One robot's episodes: how each ended, its contacts and the board's error at the end (mm)."""
    path, trials, odometry = job
    pol = pf.load(path)
    robot = from_dict(pol.robot)
    cfg = load_config("static")
    ctrl, world = controller_in_world("qbv_int8", pol, replace(cfg, bearing="true") if odometry == "true" else cfg, robot)
    if odometry == "gyro":
        with_gyro(world)
    ends, contacts, errors = [], [], []
    for i in range(trials):
        seed = layouts.eval_layout(EVAL_SEED, i)
        r = run_episode(world, ctrl, seed, seed)
        ends.append("goal" if r.success else "outside" if r.arrived else "timeout")
        contacts.append(r.collisions)
        errors.append(1000.0 * r.odometry_error_m)
    return {"robot": robot.name, "ends": ends, "contacts": contacts, "errors": errors}


def figure(rows: list[dict], title: str) -> bytes:
    plt, fig, (ax1, ax2) = new_figure(2, w=6.0, h=0.34 * len(rows) + 1.8)
    names = [r["robot"] for r in rows]
    left = np.zeros(len(rows))
    for end, color in (("goal", "tab:green"), ("outside", "tab:red"), ("timeout", "tab:grey")):
        share = np.array([100.0 * r["ends"].count(end) / len(r["ends"]) for r in rows])
        ax1.barh(range(len(rows)), share, left=left, color=color, label={"outside": "stopped outside the zone"}.get(end, end))
        left += share
    ax1.axvline(95, color="black", ls=":", lw=0.8)
    ax1.set_yticks(range(len(rows)), names)
    ax1.invert_yaxis()
    ax1.set_xlabel(f"% of {len(rows[0]['ends'])} unseen layouts")
    ax1.legend(loc="lower left", fontsize=7)
    for r in rows:
        c = np.minimum(np.array(r["contacts"]), MAX_CONTACTS)
        e = np.array(r["errors"])
        xs = [k for k in range(MAX_CONTACTS + 1) if (c == k).any()]
        hard = r["ends"].count("goal") < 0.95 * len(r["ends"])
        ax2.plot(xs, [e[c == k].mean() for k in xs], marker="o", ms=3, lw=1.2 if hard else 0.6,
                 color=None if hard else "lightgrey", label=r["robot"] if hard else None)
    ax2.axhline(150, color="black", ls=":", lw=0.8)  # the 200 mm zone less the 50 mm stop
    ax2.set_xticks(range(MAX_CONTACTS + 1), [*map(str, range(MAX_CONTACTS)), f"{MAX_CONTACTS}+"])
    ax2.set_xlabel("contacts in the episode")
    ax2.set_ylabel("board's position error at the end, mm (mean)")
    ax2.legend(fontsize=6, loc="upper left", title="under 95 % (grey: the rest)", title_fontsize=6)
    fig.suptitle(title, fontsize=8)
    return png_bytes(plt, fig, rect=(0, 0, 1, 0.96))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", required=True, help="an envelope study's output folder (its policies/)")
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("-j", "--jobs", type=int, default=2)
    ap.add_argument("-o", "--output", default="docs/envelope_limits.png")
    ap.add_argument("--odometry", choices=("board", "gyro", "true"), default="board",
                    help="the board's odometry (the figure), or an ideal gyro's heading, or the truth (a table only)")
    a = ap.parse_args()
    paths = sorted(Path(a.study, "policies").glob("*.json"))
    if not paths:
        raise SystemExit(f"envelope_limits: no policies in {Path(a.study, 'policies')}")
    with Pool(a.jobs) as pool:
        rows = pool.map(run_robot, [(str(p), a.trials, a.odometry) for p in paths])
    for r in rows:
        n = len(r["ends"])
        c = np.array(r["contacts"])
        e = np.array(r["errors"])
        by = " / ".join(f"{e[np.minimum(c, MAX_CONTACTS) == k].mean():.0f}" if (np.minimum(c, MAX_CONTACTS) == k).any()
                        else "-" for k in range(MAX_CONTACTS + 1))
        print(f"{r['robot']:32s} goals {100 * r['ends'].count('goal') / n:5.1f} %  outside "
              f"{100 * r['ends'].count('outside') / n:5.1f} %  timeouts {100 * r['ends'].count('timeout') / n:5.1f} %  "
              f"contacts {c.mean():.2f}  error by contacts 0/1/2/3/4+ (mm): {by}")
    if a.odometry != "board":
        return
    title = f"python experiments/envelope_limits.py --study ... --trials {a.trials}: exported controllers, eval seed 21"
    atomic.write_all({Path(a.output): figure(rows, title)})
    print(f"wrote {a.output}")


if __name__ == "__main__":
    main()
