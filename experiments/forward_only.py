"""What the ATtiny85's forward-only drive costs a controller that reverses (docs/firmware.md).

Not part of the package. The ATtiny85 has no pin left for motor direction: its tick drives a
negative duty as 0 and its open-loop odometry integrates what it drove (``Target.forward_only``;
the simulator drives a forward-only board's wheels the same way). This runs a policy (default:
the shipped one) on the same unseen layouts four ways:

* ``encoders``: the robot as it was trained, on a board that reverses and counts its encoders (the
  Uno's pipeline): what the ATtiny85 gives up first;
* ``h-bridge``: the same board without encoders (open-loop odometry, as on every arm below);
* ``attiny85``: the ATtiny85 as shipped: negative duties driven as 0, the odometry of the driven;
* ``chosen-odometry``: negative duties driven as 0, but the odometry integrating the chosen ones
  (what a firmware that only clamped at its pins would believe).

Per arm: goals reached, contacts per episode, stops outside the goal zone, and the share of
ticks on which the controller asked a wheel to reverse. Run from the repository root (500
layouts an arm, four arms: about 3 minutes on 2 workers)::

    python experiments/forward_only.py --trials 500
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from multiprocessing import Pool

from bvq.controllers.episode import run_episode
from bvq.experiments.registry import controller_in_world
from bvq.hil.episode import hil_config
from bvq.learn import layouts
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import robot_for

ARMS = {"encoders": "arduino-uno", "h-bridge": "arduino-uno", "attiny85": "attiny85", "chosen-odometry": "attiny85"}


class Drive:
    """The wrapped controller, counting the ticks that ask a wheel to reverse; with
    ``odometry_of_choice`` the board integrates the chosen duties rather than the driven ones."""

    def __init__(self, inner, world, odometry_of_choice: bool):
        self.inner, self.reverse, self.ticks, self.chosen = inner, 0, 0, (0.0, 0.0)
        if odometry_of_choice:
            step = world.board.tick
            world.board.tick = lambda v_l, v_r, d_l, d_r, dt: step(v_l, v_r, *self.chosen, dt)

    def reset(self, world):
        self.inner.reset(world)

    def act(self, world, sensing):
        left, right = self.chosen = self.inner.act(world, sensing)
        self.ticks += 1
        self.reverse += left < 0 or right < 0
        return left, right


def run_arm(job: tuple[str, str, int, int]) -> dict:
    arm, path, trials, eval_seed = job
    pol = pf.load(path)
    robot = robot_for(pol, None, path, ARMS[arm])
    if arm != "encoders":  # open loop
        robot = replace(robot, encoders=replace(robot.encoders, kind="none"))
    ctrl, world = controller_in_world("qbv_int8", pol, hil_config(pol, "static"), robot)
    drive = Drive(ctrl, world, arm == "chosen-odometry")
    goals = contacts = outside = 0
    for k in range(trials):
        seed = layouts.eval_layout(eval_seed, k)
        res = run_episode(world, drive, seed, seed)
        goals += res.success
        contacts += res.collisions
        outside += (not res.success) and world.reached
    return {"arm": arm, "goals": goals, "contacts": contacts, "outside": outside, "reverse": drive.reverse,
            "ticks": drive.ticks, "trials": trials}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", default=None, help="policy file [the shipped one]")
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--eval-seed", type=int, default=7)
    a = ap.parse_args()
    path = str(resolve_policy(a.policy))
    with Pool(2) as pool:
        rows = pool.map(run_arm, [(arm, path, a.trials, a.eval_seed) for arm in ARMS])
    print(f"{a.trials} unseen layouts (eval seed {a.eval_seed}), {path}:")
    for r in rows:
        n = r["trials"]
        print(f"  {r['arm']:<16} goals {100 * r['goals'] / n:5.1f} %  contacts {r['contacts'] / n:.2f}/episode  "
              f"stopped outside the zone {100 * r['outside'] / n:4.1f} %  "
              f"{100 * r['reverse'] / r['ticks']:.1f} % of ticks ask a wheel to reverse")


if __name__ == "__main__":
    main()
