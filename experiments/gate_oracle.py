"""What could a gate over the classical BV do if it knew the future? A rollout oracle.

Not part of the package. docs/training.md's memory gate switches the BV's goal bias off for a
while; every learned gate traded goals for contacts. This asks whether the action itself can
cut contacts, and whether anything the robot senses tells *when*:

* **Oracle**: every 10 ticks it replays the episode to that point (same seeds, same world: the
  simulator is deterministic) and tries the alternative drive for ``--gate-ticks`` ticks, then
  the BV for ``--horizon`` ticks, against the BV alone. It takes the alternative only if that
  window has strictly fewer contacts, reaches the goal whenever the BV's does, and ends at most
  ``--margin`` m farther from it. It sees the sensor noise to come, so it is a bound for any
  controller switching between these two drives, not a controller.
* **Alternatives** (``--alt``): ``gate`` (goal bias off, the memory trials' action) and, as
  controls for what picking the luckier of two futures is worth, ``double`` (the same change of
  the goal bias the other way: doubled), and two small perturbations with no reason to help
  (``wider``: reflex range 620 instead of 600 mm; ``slower``: base speed 0.78 instead of 0.80);
  ``none`` is the BV itself (the oracle must then equal the BV).
* **Rules** (``--rules``): on the gate oracle's decisions, each labelled by the contacts the gate
  saved in its window, the best threshold rules on one or two features the robot has (readings,
  memory counters, 1 s minima, turn command, bearing); a least-squares model of the saving on all
  of them, fitted on half the layouts and read on the other half; and the best pair run as a
  controller (gate for ``--gate-ticks`` when it holds) on the 200 memory-trials validation
  layouts. Search the rules on other layouts than those (``--first 6000000``). With
  ``--true-ranges`` the rules and the model also get what no sensor on the paper's robot gives:
  the body's true clearance to each side (simulator geometry; the controller run keeps to the
  robot's features).

Run from the repository root (2 workers; 200 layouts take about 2 minutes per alternative)::

    python experiments/gate_oracle.py --layouts 200 --alt gate double wider slower
    python experiments/gate_oracle.py --layouts 300 --first 6000000 --alt gate --rules [--true-ranges]
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
from dataclasses import replace
from multiprocessing import Pool
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from memory_trials import GAINS, VALIDATION, Memory, evaluate  # noqa: E402

from bvq.controllers.base import Controller  # noqa: E402
from bvq.controllers.classical_bv import ClassicalBV  # noqa: E402
from bvq.controllers.episode import run_episode  # noqa: E402
from bvq.learn import layouts  # noqa: E402
from dataclasses import replace as _replace  # noqa: E402

from bvq.robot import DEFAULT as DEFAULT_ROBOT  # noqa: E402
from bvq.sim.config import load_config  # noqa: E402

#: the world these trials ran in before the robot profile: the true bearing, and the episode over
#: at the first tick inside the 0.2 m goal zone (no odometry, no closest-approach stop)
ENTRY_CFG = _replace(load_config("static"), bearing="true")
ENTRY_ROBOT = _replace(DEFAULT_ROBOT, goal=_replace(DEFAULT_ROBOT.goal, stop_mm=DEFAULT_ROBOT.goal.radius_mm))
from bvq.sim.space import RAY_FILTER  # noqa: E402
from bvq.sim.world import World  # noqa: E402
from bvq.stats import welch  # noqa: E402

TICKS = 10  #: ticks per decision, as the memory trials' gate
ALTS = {
    "none": GAINS,
    "gate": replace(GAINS, k_goal=0.0),
    "double": replace(GAINS, k_goal=2 * GAINS.k_goal),
    "wider": replace(GAINS, range_mm=620),
    "slower": replace(GAINS, base=0.78),
}
FEATURES = ("nearest mm", "goal-side mm", "other-side mm", "|bearing| deg", "goal-side memory",
            "other-side memory", "goal-side 1 s min", "other-side 1 s min", "turn to goal 0.2 s",
            "turn to goal 1 s", "contact ticks 1 s", "bearing deg")
#: ``--true-ranges``: what no sensor on the paper's robot gives (the simulator's geometry)
TRUE_FEATURES = ("true goal-side 45 deg m", "true other-side 45 deg m", "true goal-side 90 deg m",
                 "true other-side 90 deg m", "true goal-side 135 deg m", "true other-side 135 deg m",
                 "true nearest m", "true nearest, deg to goal side")


def signed_bearing(s) -> int:
    """The goal bearing in binary-angle units, positive with the goal to the left."""
    return s.bearing - 65536 if s.bearing >= 32768 else s.bearing


def features(s, mem: Memory, hist: list) -> tuple[float, ...]:
    """What the robot knows at a decision, with the goal's side first (the BV is symmetric)."""
    b = signed_bearing(s)
    deg = b * 360 / 65536
    g, o = (0, 1) if b > 0 else (1, 0)  # indices of the goal's side and the other (left, right)
    h = hist[-50:] or [(s.mm_left, s.mm_right, 0.0, False)]
    mm, held = (s.mm_left, s.mm_right), (mem.left, mem.right)
    least = (min(x[0] for x in h), min(x[1] for x in h))
    sign = 1.0 if b > 0 else -1.0  # turn command (right - left duty) towards the goal is positive
    return (min(mm), mm[g], mm[o], abs(deg), held[g], held[o], least[g], least[o],
            sign * float(np.mean([x[2] for x in h[-TICKS:]])), sign * float(np.mean([x[2] for x in h])),
            float(sum(x[3] for x in h)), deg)


def true_ranges(w, s) -> tuple[float, ...]:
    """The body's true clearance along 45, 90 and 135 deg off the heading on each side (goal
    side first) and to the nearest obstacle in any direction, with that direction."""
    x, y, th = w.pose
    r = w.robot.radius_m
    side = 1 if signed_bearing(s) > 0 else -1  # +1: the goal lies to the left
    out = []
    for deg in (45, 90, 135):
        for sd in (side, -side):
            a = th + math.radians(deg) * sd
            hit = w.space.segment_query_first((x, y), (x + math.cos(a), y + math.sin(a)), 0.0, RAY_FILTER)
            out.append((1.0 if hit is None else hit.alpha) - r)
    q = w.space.point_query_nearest((x, y), 1.0, RAY_FILTER)
    if q is None:
        return (*out, 1.0 - r, 0.0)
    rel = (math.atan2(q.point.y - y, q.point.x - x) - th + math.pi) % (2 * math.pi) - math.pi
    return (*out, q.distance - r, math.degrees(rel) * side)


class Replay:
    """One layout, driven again from its start along a list of per-decision drive choices."""

    def __init__(self, seed: int, alt: str, truth: bool = False):
        self.world, self.seed, self.truth = World(ENTRY_CFG, robot=ENTRY_ROBOT), seed, truth
        self.drives = (ClassicalBV(), ClassicalBV(ALTS[alt]))
        self.mem = Memory()

    def to(self, prefix: list[int]):
        """Sensing and features after ``prefix``; None once the episode has ended."""
        w, mem, hist = self.world, self.mem, []
        s = w.reset(self.seed, self.seed)
        mem.reset()
        for a in prefix:
            for _ in range(TICKS):
                mem.state(s)
                out = self.drives[a].act(w, s)
                hist.append((s.mm_left, s.mm_right, out[1] - out[0], w.contact))
                w.step(*out)
                mem.tick()
                s = w.sense()
                if w.reached or w.steps >= w.cfg.max_steps:
                    return None
        f = features(s, mem, hist)
        return s, mem.state(s), f + true_ranges(w, s) if self.truth else f

    def window(self, prefix: list[int], a: int, gate: int, horizon: int) -> tuple[int, bool, float]:
        """Contacts, goal reached and goal distance after drive ``a`` for ``gate`` ticks, then the BV."""
        w = self.world
        s = self.to(prefix)[0]
        c0 = w.collisions
        for i in range(gate + horizon):
            w.step(*self.drives[a if i < gate else 0].act(w, s))
            s = w.sense()
            if w.reached or w.steps >= w.cfg.max_steps:
                break
        return w.collisions - c0, w.reached, math.dist(w.pose[:2], w.goal[:2])


def oracle_episode(args) -> tuple:
    """(success, contacts, decisions taken, decisions) and per decision (state, features, saved, ok)."""
    seed, alt, gate, horizon, margin, truth = args
    rp = Replay(seed, alt, truth)
    acts, log = [], []
    while (at := rp.to(acts)) is not None:
        c0, r0, d0 = rp.window(acts, 0, gate, horizon)
        c1, r1, d1 = rp.window(acts, 1, gate, horizon)
        ok = (r1 or not r0) and d1 <= d0 + margin
        log.append((at[1], at[2], c0 - c1, ok))
        acts.append(int(c1 < c0 and ok))
    w = rp.world
    return bool(w.reached), int(w.collisions), sum(acts), len(acts), log


def rules(logs: list, top: int = 60) -> list[tuple]:
    """Threshold rules on one feature or two, ranked by contacts saved minus windows made worse."""
    rows = [d for log in logs for d in log]
    x = np.array([d[1] for d in rows], float)
    saved, ok = np.array([d[2] for d in rows]), np.array([d[3] for d in rows])

    def score(m):
        return int(saved[m & ok].sum() - (~ok[m]).sum()), int(m.sum()), int(((saved > 0) & ok)[m].sum()), \
            int(((saved < 0) | ~ok)[m].sum())

    seen: set[bytes] = set()

    def new(m) -> bool:  # thresholds that select the same decisions are one rule
        key = np.packbits(m).tobytes()
        return not (key in seen or seen.add(key))

    single = []
    for j in range(x.shape[1]):
        for t in np.unique(np.quantile(x[:, j], np.linspace(0.02, 0.98, 25))):
            for le in (True, False):
                m = x[:, j] <= t if le else x[:, j] > t
                if new(m):
                    single.append((score(m), ((j, le, float(t)),), m))
    single.sort(key=lambda r: -r[0][0])
    pairs = [(score(m), a[1] + b[1], m) for a, b in itertools.combinations(single[:top], 2)
             if a[1][0][0] != b[1][0][0] and new(m := a[2] & b[2])]
    return sorted(single + pairs, key=lambda r: -r[0][0])


def held_out(logs: list, tops=(25, 50, 100, 200, 400)) -> list[tuple]:
    """Least squares of a decision's net saving (contacts saved; -1 for a window that loses the
    goal or ground) on the features, linear and quadratic, fitted on the first half of the
    layouts; the net saving of its top-ranked decisions on the other half."""
    half = len(logs) // 2

    def data(part):
        rows = [d for log in part for d in log]
        return np.array([d[1] for d in rows], float), np.array([d[2] if d[3] else -1.0 for d in rows])

    (xa, ya), (xb, yb) = data(logs[:half]), data(logs[half:])
    mu, sd = xa.mean(0), xa.std(0) + 1e-9
    za, zb = (xa - mu) / sd, (xb - mu) / sd
    iu = np.triu_indices(za.shape[1])
    out = []
    for name, f in (("linear", lambda z: z), ("quadratic", lambda z: np.hstack([z, z[:, iu[0]] * z[:, iu[1]]]))):
        a, b = (np.hstack([f(z), np.ones((len(z), 1))]) for z in (za, zb))
        w = np.linalg.solve(a.T @ a + np.eye(a.shape[1]), a.T @ ya)  # ridge 1: the fit stays defined
        pick = np.argsort(-(b @ w))
        out += [(name, k, float(yb[pick[:k]].sum()), int((yb[pick[:k]] > 0).sum()), int((yb[pick[:k]] < 0).sum()))
                for k in tops]
    return out


def describe(rule) -> str:
    return " and ".join(f"{(FEATURES + TRUE_FEATURES)[j]} {'<=' if le else '>'} {t:.4g}" for j, le, t in rule)


class RuleGate(Controller):
    """The classical BV, its goal bias off for ``hold`` ticks whenever ``rule`` holds at a decision."""

    name = "rule gate"

    def __init__(self, rule, hold: int):
        self.rule, self.hold = rule, hold
        self.drives = (ClassicalBV(), ClassicalBV(ALTS["gate"]))

    def reset(self, world) -> None:
        self.mem, self.hist, self.i, self.left = Memory(), [], 0, 0
        self.mem.reset()

    def act(self, world, s):
        self.mem.state(s)
        if self.i % TICKS == 0 and self.left == 0:
            f = features(s, self.mem, self.hist)
            if all((f[j] <= t) == le for j, le, t in self.rule):
                self.left = self.hold
        out = self.drives[int(self.left > 0)].act(world, s)
        self.left = max(0, self.left - 1)
        self.hist.append((s.mm_left, s.mm_right, out[1] - out[0], world.contact))
        self.mem.tick()
        self.i += 1
        return out

    def memory_bytes(self) -> int:
        return 0


def bv_job(seed: int):
    return run_episode(World(ENTRY_CFG, robot=ENTRY_ROBOT), ClassicalBV(), seed=seed, layout_seed=seed)


def row(name: str, res: list, base: list) -> str:
    c = [r[1] for r in res]
    w = welch(c, [r.collisions for r in base])
    taken = f"{sum(r[2] for r in res)}/{sum(r[3] for r in res)}" if len(res[0]) > 2 else "-"
    return f"{name} | {sum(r[0] for r in res)}/{len(res)} | {np.mean(c):.3f} | {taken} | {w.t:.2f} | {w.p:.3g}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layouts", type=int, default=200)
    ap.add_argument("--first", type=int, default=VALIDATION.start, help="first training-range layout seed")
    ap.add_argument("--alt", nargs="+", choices=sorted(ALTS), default=["gate", "double", "wider", "slower"])
    ap.add_argument("--gate-ticks", type=int, default=50, help="ticks the alternative drives in a trial window")
    ap.add_argument("--horizon", type=int, default=300, help="ticks of BV after it")
    ap.add_argument("--margin", type=float, default=0.1, help="m the window may end farther from the goal")
    ap.add_argument("--rules", action="store_true", help="rank feature rules on the gate's decisions, run the best")
    ap.add_argument("--true-ranges", action="store_true",
                    help="with --rules: add the simulator's true side clearances to the features")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    if a.layouts < 1 or a.first < 0 or a.first + a.layouts > layouts.EVAL_BASE:
        ap.error(f"layouts must lie in the training range [0, {layouts.EVAL_BASE})")
    if a.rules and "gate" not in a.alt:
        ap.error("--rules needs --alt gate")
    if a.true_ranges and not a.rules:
        ap.error("--true-ranges needs --rules")
    if a.gate_ticks < 1 or a.horizon < 0 or a.margin < 0:
        ap.error("--gate-ticks must be at least 1, --horizon and --margin at least 0")
    seeds = [layouts.train_layout(a.first + i) for i in range(a.layouts)]
    with Pool(a.jobs) as pool:
        base = pool.map(bv_job, seeds)
        print("drive | success | contacts/ep | decisions switched | Welch t vs BV | p")
        print(row("classical BV", [(r.success, r.collisions) for r in base], base), flush=True)
        logs = {}
        for alt in a.alt:
            res = pool.map(oracle_episode, [(s, alt, a.gate_ticks, a.horizon, a.margin, a.true_ranges) for s in seeds], chunksize=1)
            logs[alt] = [r[4] for r in res]
            print(row(f"oracle, {alt}", res, base), flush=True)
    if a.rules:
        ranked = rules(logs["gate"])
        dec = [d for log in logs["gate"] for d in log]
        print(f"\n{len(dec)} decisions: switching helps in {sum(d[2] > 0 and d[3] for d in dec)}, "
              f"hurts in {sum(d[2] < 0 or not d[3] for d in dec)}")
        print("contacts saved - windows worse | decisions | helped | hurt | rule")
        for (net, n, good, bad), rule, _ in ranked[:10]:
            print(f"{net} | {n} | {good} | {bad} | {describe(rule)}")
        print("\nheld out: model | top decisions | net saving on the other half | helped | hurt")
        for name, k, net, good, bad in held_out(logs["gate"]):
            print(f"{name} | {k} | {net:.0f} | {good} | {bad}")
        best = next(r[1] for r in ranked if len(r[1]) == 2 and all(j < len(FEATURES) for j, _, _ in r[1]))
        got, ref = evaluate(RuleGate(best, a.gate_ticks), 200, "val"), evaluate(ClassicalBV(), 200, "val")
        print("\nbest pair as a controller on the 200 validation layouts:")
        print(row(f"rule gate ({describe(best)})", [(r.success, r.collisions) for r in got], ref))
        print(row("classical BV", [(r.success, r.collisions) for r in ref], ref))


if __name__ == "__main__":
    main()
