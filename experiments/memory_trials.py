"""Trials behind docs/training.md's "memory" section: can a learned BV use a short memory?

Not part of the package: nothing here is exported to firmware. It tests one idea before it is
worth a pipeline stage, a C twin and verification: the classical BV's contacts come from the
side, out of its sensors' sight, mostly while its goal bias turns it back towards an obstacle
it has just passed. A memory can tell it so.

* **Memory**: per side, a counter set to ``HOLD`` ticks (1 s) whenever that side reads under
  ``NEAR_MM`` and counted down each tick. The state bit is 1 when the goal lies on a side whose
  counter is running ("the goal side was blocked a moment ago").
* **State**: the wide encoder (nearest reading in 15 cm bins over 0-60 cm x 8 bearing sectors)
  times the memory bit: 80 states.
* **Actions** gate the classical BV itself (its reflex, base speed and goal bias, float, as in
  ``bvq.controllers.classical_bv``): action k scales its goal bias by ``--gates[k]``; by default
  0 = the classical BV (1.0), 1 = the same with the goal bias off (0.0). ``--inh`` and
  ``--reach`` give each action its own reflex gain and range instead of the BV's (a cautious
  drive: ``--gates 1 1 --inh 1.8 3.6 --reach 600 800``).
  The zero table (ties go to action 0) *is* the classical BV, so learning starts at the baseline.
* **Learning**: hybrid-careful's rewards (+10, -20 per contact, -0.1 per decision, progress
  shaping 1/m), gamma 0.99 per decision (``--gamma``), a decision every ``--ticks`` ticks, a
  new layout every episode, alpha falling geometrically from 0.1 to 0.01, the mean of the last
  500 tables.
  With ``--linear`` the values are linear in shared features instead (one-hot distance bin,
  one-hot bearing sector, the bit, and the bit times each of those), so every update moves
  all states that share a feature; the learned values still form the same 80 x 2 table.
* **Hand rule**: the same state with a fixed table, goal bias off whenever the bit is set.
* **Layouts**: 100 evaluation layouts per ``--eval-seeds`` entry (an "all" row pools them),
  and with ``--validate N`` N training-range layouts the learner never draws, for choosing
  among tables without looking at evaluation layouts.

Run from the repository root (2 workers; 10,000 episodes take 1-2.5 minutes each)::

    python experiments/memory_trials.py --seeds 0 1 2 3 4 5 6 7 --validate 200 --eval-seeds 0 1 2 3 4
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from multiprocessing import Pool

import numpy as np

from bvq.controllers.base import Controller
from bvq.controllers.classical_bv import BVGains, ClassicalBV
from bvq.controllers.episode import run_episode
from bvq.learn import layouts
from bvq.pipeline.reference import bearing_bin, distance_bin
from dataclasses import replace as _replace  # noqa: E402

from bvq.robot import DEFAULT as DEFAULT_ROBOT  # noqa: E402
from bvq.sim.config import load_config

#: the world these trials ran in before the robot profile: the true bearing, and the episode over
#: at the first tick inside the 0.2 m goal zone (no odometry, no closest-approach stop)
ENTRY_CFG = _replace(load_config("static"), bearing="true")
ENTRY_ROBOT = _replace(DEFAULT_ROBOT, goal=_replace(DEFAULT_ROBOT.goal, stop_mm=DEFAULT_ROBOT.goal.radius_mm))
from bvq.sim.world import World
from bvq.stats import welch

NEAR_MM = 600  #: the BV reflex's range
HOLD = 50  #: ticks (1 s) a reading under NEAR_MM is remembered
#: training-range layouts kept out of training, for choosing among tables (``--validate``)
VALIDATION = range(5_000_000, 5_001_000)
EDGES = (150, 300, 450, 600)  #: the wide encoder's bins
N_STATES = 5 * 8 * 2
GAINS = BVGains()


class Memory:
    """The per-side counters and the state index they give, one tick at a time."""

    def __init__(self, near_mm: int = NEAR_MM, hold: int = HOLD):
        self.near_mm, self.hold = near_mm, hold

    def reset(self) -> None:
        self.left = self.right = 0

    def state(self, s) -> int:
        if s.mm_left < self.near_mm:
            self.left = self.hold
        if s.mm_right < self.near_mm:
            self.right = self.hold
        b = s.bearing
        blocked = (0 < b < 32768 and self.left > 0) or (b > 32768 and self.right > 0)
        cell = distance_bin(EDGES, min(s.mm_left, s.mm_right)) * 8 + bearing_bin(8, s.bearing)
        return cell * 2 + int(blocked)

    def tick(self) -> None:
        self.left = max(0, self.left - 1)
        self.right = max(0, self.right - 1)


def action_gains(gates, inh=None, reach=None) -> tuple[BVGains, ...]:
    """The classical BV's gains per action: goal bias scaled by its gate, its own reflex if given."""
    inh = inh or [GAINS.k_inh] * len(gates)
    reach = reach or [GAINS.range_mm] * len(gates)
    return tuple(replace(GAINS, k_goal=g * GAINS.k_goal, k_inh=k, range_mm=int(r))
                 for g, k, r in zip(gates, inh, reach, strict=True))


class GatedBV(Controller):
    """The classical BV gated by a table over the memory state, deciding every ``ticks`` ticks."""

    def __init__(self, q: np.ndarray, gains: tuple[BVGains, ...], ticks: int, name: str, memory: Memory):
        self.q, self.ticks, self.name, self.memory = q, ticks, name, memory
        self.drives = [ClassicalBV(g) for g in gains]

    def reset(self, world) -> None:
        self.memory.reset()
        self.i = 0

    def act(self, world, s):
        st = self.memory.state(s)
        if self.i % self.ticks == 0:
            self.a = int(np.argmax(self.q[st]))
        self.i += 1
        out = self.drives[self.a].act(world, s)
        self.memory.tick()
        return out

    def memory_bytes(self) -> int:
        return self.q.size + 2


def shared_features() -> np.ndarray:
    """``--linear``'s features per state: 1, distance bin, bearing sector, bit, bit x bin, bit x sector."""
    rows = []
    for s in range(N_STATES):
        (d, sector), bit = divmod(s // 2, 8), s % 2
        one = np.concatenate([np.eye(5)[d], np.eye(8)[sector]])
        rows.append(np.concatenate([[1.0, bit], one, bit * one]))
    return np.array(rows)


def train(mem: Memory, gains: tuple[BVGains, ...], episodes: int, seed: int, ticks: int, collision: float,
          alpha_end: float, gamma: float, linear: bool = False) -> np.ndarray:
    """Q-learning of the gate; linear in ``shared_features`` or, by default, one value per state.

    Both are one update: with features F, a step on (s, a) moves column a by (F F^T)[s] / |F[s]|^2
    times the step, and the tabular case is F = I (only q[s, a] moves, by the step itself).
    """
    feats = shared_features() if linear else np.eye(N_STATES)
    gram = feats @ feats.T
    world = World(ENTRY_CFG, robot=ENTRY_ROBOT)
    bvs = [ClassicalBV(g) for g in gains]
    q = np.zeros((N_STATES, len(gains)))
    acc = np.zeros_like(q)
    rng = np.random.default_rng(seed)
    cap = world.cfg.max_steps
    for ep in range(episodes):
        f = ep / max(1, episodes - 1)
        eps, alpha = 1.0 - 0.9 * f, 0.1 * (alpha_end / 0.1) ** f
        world_seed = int(rng.integers(0, layouts.EVAL_BASE))
        layout = int(rng.integers(0, layouts.EVAL_BASE))
        if layout in VALIDATION:  # not drawn by seeds 0-7 within 40,000 episodes; moved, not redrawn
            layout += len(VALIDATION)
        explore, randa = rng.random(cap) < eps, rng.integers(0, len(gains), cap)
        sens = world.reset(world_seed, layout)
        mem.reset()
        s = mem.state(sens)
        phi = -math.dist(world.pose[:2], world.goal[:2])
        for i in range(cap):
            a = int(randa[i]) if explore[i] else int(np.argmax(q[s]))
            r = -0.1
            for k in range(ticks):
                if k:
                    mem.state(sens)
                tick = world.step(*bvs[a].act(world, sens))
                mem.tick()
                r += collision * tick.new_collisions
                sens = world.sense()
                if tick.reached or world.steps >= cap:
                    break
            s2 = mem.state(sens)
            if tick.reached:
                target = r + 10.0 - phi
            else:
                phi2 = -math.dist(world.pose[:2], world.goal[:2])
                target = r + phi2 - phi + gamma * q[s2].max()
                phi = phi2
            q[:, a] += alpha * (target - q[s, a]) / gram[s, s] * gram[s]
            s = s2
            if tick.reached or world.steps >= cap:
                break
        if ep >= episodes - 500:
            acc += q
    return acc / min(500, episodes)


def evaluate(ctrl: Controller, trials: int, eval_seed: int | str) -> list:
    """Episodes on the evaluation layouts of ``eval_seed``, or ``"val"``: the validation layouts."""
    world = World(ENTRY_CFG, robot=ENTRY_ROBOT)
    if eval_seed == "val":
        seeds = list(VALIDATION[:trials])
    else:
        seeds = [layouts.eval_layout(eval_seed, i) for i in range(trials)]
    return [run_episode(world, ctrl, seed=x, layout_seed=x) for x in seeds]


def job(args):
    kind, seed, episodes, ticks, trials, validate, eval_seeds, collision, alpha_end, gamma, near_mm, hold, gains, \
        linear = args
    mem = Memory(near_mm, hold)
    if kind == "hand":
        q = np.zeros((N_STATES, 2))
        q[1::2, 1] = 1.0  # goal bias off whenever the bit is set
        ctrl = GatedBV(q, action_gains((1.0, 0.0)), 1, "hand rule", mem)
    elif kind == "bv":
        ctrl = ClassicalBV()
    else:
        q = train(mem, gains, episodes, seed, ticks, collision, alpha_end, gamma, linear)
        ctrl = GatedBV(q, gains, ticks, f"learned, seed {seed}", mem)
    runs = {"val": evaluate(ctrl, validate, "val")} if validate else {}
    return ctrl.name, {**runs, **{e: evaluate(ctrl, trials, e) for e in eval_seeds}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=10000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--ticks", type=int, default=10, help="control ticks per decision")
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--eval-seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--validate", type=int, default=0, metavar="N",
                    help="also run N validation layouts (training range, never trained on): row 'val'")
    ap.add_argument("--collision", type=float, default=-20.0, help="reward per new contact")
    ap.add_argument("--alpha-end", type=float, default=0.01, help="alpha at the last episode (from 0.1)")
    ap.add_argument("--gamma", type=float, default=0.99, help="discount per decision")
    ap.add_argument("--near-mm", type=int, default=NEAR_MM, help="a reading under this sets the memory")
    ap.add_argument("--hold", type=int, default=HOLD, help="ticks a near reading is remembered")
    ap.add_argument("--gates", type=float, nargs="+", default=[1.0, 0.0],
                    help="goal-bias factor of each action (the first is the untrained choice)")
    ap.add_argument("--inh", type=float, nargs="+", help="reflex gain k_inh of each action (default: the BV's)")
    ap.add_argument("--reach", type=int, nargs="+", help="reflex range in mm of each action (default: the BV's)")
    ap.add_argument("--linear", action="store_true", help="values linear in shared features, not a table")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    for opt in ("inh", "reach"):
        if getattr(a, opt) and len(getattr(a, opt)) != len(a.gates):
            ap.error(f"--{opt} needs one value per action ({len(a.gates)}, as --gates)")
    if not 0 <= a.validate <= len(VALIDATION):
        ap.error(f"--validate takes 0 to {len(VALIDATION)} layouts")
    gains = action_gains(a.gates, a.inh, a.reach)
    rest = (a.trials, a.validate, a.eval_seeds, a.collision, a.alpha_end, a.gamma, a.near_mm, a.hold, gains, a.linear)
    jobs = [("bv", 0, 0, 1, *rest), ("hand", 0, 0, 1, *rest)]
    jobs += [("learn", s, a.episodes, a.ticks, *rest) for s in a.seeds]
    rows = []
    with Pool(a.jobs) as pool:
        for row in pool.imap(job, jobs):  # in order; a line per finished job, as training is slow
            rows.append(row)
            print(f"[{len(rows)}/{len(jobs)}] {row[0]} done", file=sys.stderr, flush=True)
    def with_all(by_seed: dict) -> dict:  # all evaluation sets together: a cut too small for 100 trials may show
        pooled = [r for e in a.eval_seeds for r in by_seed[e]]
        return {**by_seed, "all": pooled} if len(a.eval_seeds) > 1 else by_seed

    base = with_all(rows[0][1])
    print("controller | eval seed | success | contacts/ep | Welch t vs BV | p")
    for name, by_seed in rows:
        for e, res in with_all(by_seed).items():
            c = [r.collisions for r in res]
            w = welch(c, [r.collisions for r in base[e]])
            print(f"{name} | {e} | {sum(r.success for r in res)}/{len(res)} | {np.mean(c):.2f} | "
                  f"{w.t:.2f} | {w.p:.3f}")

if __name__ == "__main__":
    main()
