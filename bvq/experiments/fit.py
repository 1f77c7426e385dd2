"""``bvq train`` for the user's own robot: the classical BV tuned for its profile, the memory
gate trained over that BV from several seeds, one policy chosen on validation layouts, and a
table on unseen layouts against the tuned BV and the BV with the shipped gains.

Three blocks of layouts, none ever trained on (:mod:`bvq.learn.layouts`):

* tuning: ``eval_layout(VALIDATION_SEED, i)``, ``i < tune_trials`` (the BV's gain grid);
* choosing: the next ``select_trials`` of the same seed (the trained tables and the tuned BV as
  a zero table, the candidate the firmware runs when learning does not pay);
* testing: ``eval_layout(TEST_SEED, i)``, ``i < test_trials``, only for the report.

Every job goes through the experiments' cached runner, so an interrupted run resumes from its
cache folder and the jobs run in local processes or on a Dask cluster.
"""

from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass
from typing import Callable

from bvq.controllers.classical_bv import BVGains
from bvq.experiments import trials as tr
from bvq.experiments.geometry import Choice, choose
from bvq.experiments.runner import Cache, Stats, policy_id, run_all
from bvq.learn import layouts
from bvq.learn.learners import zeros
from bvq.learn.tune import GRID, points
from bvq.learn.variants import get_variant, with_bv_gains
from bvq.pipeline import policy as pf
from bvq.robot import RobotProfile
from bvq.settings import to_dict
from bvq.sim.config import config_to_dict, load_config
from bvq.sim.world import World
from bvq.stats import mean_ci95, wilson_ci95

VALIDATION_SEED = 20
TEST_SEED = 21
#: the choosing rule's tolerance: the fewest contacts within this many points of the best success
TOLERANCE_PCT = 1.0


@dataclass(frozen=True)
class FitPlan:
    """How much of each stage a fit runs (``bvq train``'s options)."""

    scenario: str = "static"
    variant: str = "memory-gate"
    seeds: int = 8  #: training seeds at most, ``seed * 1000 + k`` (with 4, 3 outer seeds of 5 got no gate)
    round_seeds: int = 4  #: seeds trained a round; stop after the first round whose choice is a table (0: all at once)
    episodes: int = 5000
    tune_trials: int = 60
    select_trials: int = 300  #: 100 chose a worse gate on 1 outer seed of 5 (docs/robot.md)
    test_trials: int = 200
    test_every_seed: bool = False  #: also run every trained table on the test block (the study's replicates)
    randomize: int = 0  #: train the gate over this many units of the spread's training range (0: the profile's robot)
    parts: tuple[str, ...] | None = None  #: the parts those units vary (None: all, bvq.sim.units.FACTORS)
    #: the scenario the gates train in (None: ``scenario``, which tunes, chooses and tests): ``noisy``
    #: trains on 5 % reading noise, so a table cannot key on exact readings (docs/simulation.md)
    train_scenario: str | None = None


@dataclass
class Row:
    """One controller on a block of layouts."""

    name: str
    successes: int
    trials: int
    contacts: list[int]
    stopped_out: int = 0  #: episodes the board ended, sure it had arrived, outside the goal zone

    @property
    def rate(self) -> float:
        return self.successes / self.trials

    def summary(self) -> dict:
        lo, hi = wilson_ci95(self.successes, self.trials)
        m, clo, chi = mean_ci95(self.contacts)  # a t interval: clipped at 0, contacts cannot be fewer
        return {"name": self.name, "success": self.rate, "success_ci": [lo, hi], "trials": self.trials,
                "contacts": m, "contacts_ci": [max(0.0, clo), chi], "stopped_out": self.stopped_out / self.trials}


@dataclass
class Fit:
    policy: pf.Policy  #: what to export: the chosen table, or the tuned BV as a zero table
    gains: BVGains
    learned: bool  #: the chosen candidate is a trained table (False: the tuned BV)
    validation: list[Row]  #: the candidates on the choosing block, in order: BV, then the seeds
    test: list[Row]  #: exported, tuned BV, shipped BV on the test block
    seeds: list[Row]  #: every trained table on the test block (``test_every_seed``; else empty)
    log: str = ""  #: the chosen table's training log (the first seed's when the tuned BV is chosen)
    ran: int = 0  #: jobs run, the rest came from the cache
    cached: int = 0


@dataclass
class _Rounds:
    """What the training rounds leave: the candidates (the tuned BV first), their rows on the
    choosing block, the choice among them, and the jobs run."""

    cands: list[str]
    trainings: dict[str, dict]  #: policy id -> training spec
    trained: dict[str, dict]  #: policy id -> training output
    val: list[Row]
    pick: Choice | None
    stats: Stats


def _layouts(seed: int, start: int, n: int) -> list[int]:
    return [layouts.eval_layout(seed, i) for i in range(start, start + n)]


def row_of(name: str, specs: list[dict], results: dict, cap: int = 0) -> Row:
    """``cap``: the world's step cap; a failed episode that ended before it was a stop outside the zone."""
    ms = [results[tr.key_of(s)]["metrics"] for s in specs]
    out = sum(1 for m in ms if not m["success"] and m["steps"] < cap)
    return Row(name, sum(m["success"] for m in ms), len(ms), [m["collisions"] for m in ms], out)


def _trials(controller: str, sim: dict, robot: dict, seeds: list[int], policy: str | None = None,
            gains: dict | None = None) -> list[dict]:
    return [tr.trial_spec(controller, sim, s, s, policy, robot, gains=gains) for s in seeds]


def _bv_policy(variant, robot: RobotProfile, scenario: str, sim_cfg) -> pf.Policy:
    """The tuned BV as the firmware runs it: the gate over it with a zero table (ties to action 0)."""
    pipe = variant.pipeline(robot.board.name)
    return pf.Policy(
        q=zeros(pipe.n_states, pipe.n_actions), encoder=variant.encoder,
        actions=variant.actions, reflex=variant.reflex, variant="tuned-bv", robot=to_dict(robot),
        config={"scenario": scenario, "sim": config_to_dict(sim_cfg)},
        training={"decision_ticks": variant.train.get("decision_ticks", 1), "episodes": 0,
                  "board": robot.board.name, "scenario": scenario, "variant": {"name": "tuned-bv",
                  "doc": "the classical BV with this robot's tuned gains, no learned table"}})


def tune_gains(robot: dict, sim: dict, plan: FitPlan, cache: Cache, executor, on_done=None):
    """The grid on the tuning block: the gains :func:`choose` keeps, every point's row, the run's stats."""
    seeds = _layouts(VALIDATION_SEED, 0, plan.tune_trials)
    grid = points(GRID)
    specs = {i: _trials("classical_bv", sim, robot, seeds, gains=asdict(g)) for i, g in enumerate(grid)}
    results, _, stats = run_all({}, [s for v in specs.values() for s in v], cache, executor, on_done)
    rows = [row_of(f"bv {i}", specs[i], results) for i in range(len(grid))]
    pick = choose([(r.successes, sum(r.contacts) / r.trials, r.trials) for r in rows], TOLERANCE_PCT)
    return grid[pick.index], rows, stats


def fit(robot: RobotProfile, plan: FitPlan, seed: int, cache: Cache, executor,
        on_stage: Callable[[str, int, int], None] | None = None) -> Fit:
    """Tune, train, choose and test for ``robot``; ``on_stage(stage, done, total)`` reports progress."""
    def progress(stage):
        return (lambda d, t: on_stage(stage, d, t)) if on_stage else None

    cfg = load_config(plan.scenario)
    sim, rd = config_to_dict(cfg), to_dict(robot)
    gains, _, st1 = tune_gains(rd, sim, plan, cache, executor, progress("tuning the BV"))
    g = asdict(gains)
    variant = with_bv_gains(get_variant(plan.variant), **g)
    bv = _bv_policy(variant, robot, plan.scenario, cfg)
    bv_text = pf.dumps(bv)
    bv_id = "file:" + hashlib.sha256(bv_text.encode()).hexdigest()
    r = _rounds(plan, seed, sim, rd, g, (bv_id, bv_text), cache, executor, progress)
    cands, trainings, trained, val = r.cands, r.trainings, r.trained, r.val
    chosen = cands[r.pick.index]
    texts = {bv_id: bv_text, **{pid: out["policy"] for pid, out in trained.items()}}
    test_seeds = _layouts(TEST_SEED, 0, plan.test_trials)
    test_specs = {"exported": _trials("qbv_int8", sim, rd, test_seeds, policy=chosen),
                  "tuned BV": _trials("classical_bv", sim, rd, test_seeds, gains=g),
                  "shipped BV": _trials("classical_bv", sim, rd, test_seeds)}
    every = {f"seed {trainings[c]['seed']}": _trials("qbv_int8", sim, rd, test_seeds, policy=c)
             for c in trainings} if plan.test_every_seed else {}
    results, _, st3 = run_all({}, [s for v in (*test_specs.values(), *every.values()) for s in v], cache, executor,
                              progress("testing"), texts)
    cap = World(cfg, robot=robot).max_steps
    test = [row_of(name, s, results, cap) for name, s in test_specs.items()]
    seeds = [row_of(name, s, results, cap) for name, s in every.items()]
    log = trained[chosen if chosen in trained else cands[1]]["log"]
    return Fit(pf.loads(texts[chosen], where="chosen policy"), gains, chosen != bv_id, val, test, seeds, log,
               st1.ran + r.stats.ran + st3.ran, st1.cached + r.stats.cached + st3.cached)


def _rounds(plan: FitPlan, seed: int, sim: dict, rd: dict, g: dict, bv: tuple[str, str], cache: Cache, executor,
            progress):
    """Train ``plan.round_seeds`` seeds at a time and put each round's tables on the choosing block
    beside the tuned BV, until a round's choice is a trained table or ``plan.seeds`` are trained:
    on the shipped robot's five outer seeds this chose what eight at once do, after one round on
    three."""
    bv_id, bv_text = bv
    pick_seeds = _layouts(VALIDATION_SEED, plan.tune_trials, plan.select_trials)
    step = plan.round_seeds or plan.seeds
    r = _Rounds([bv_id], {}, {}, [], None, Stats())
    results: dict = {}
    for first in range(0, plan.seeds, step):
        new = {}
        for k in range(first, min(first + step, plan.seeds)):
            spec = tr.training_spec(plan.variant, plan.train_scenario or plan.scenario, plan.episodes,
                                    seed * 1000 + k, rd, gains=g,
                                    randomize=plan.randomize, factors=plan.parts if plan.randomize else None)
            new[policy_id(tr.key_of(spec))] = spec
        todo = ([bv_id] if first == 0 else []) + list(new)
        specs = [s for c in todo for s in _trials("qbv_int8", sim, rd, pick_seeds, policy=c)]
        stage = "training and choosing" + (f" (round {first // step + 1})" if step < plan.seeds else "")
        texts = {bv_id: bv_text, **{pid: out["policy"] for pid, out in r.trained.items()}}
        got, out, st = run_all(new, specs, cache, executor, progress(stage), texts)
        results.update(got)
        r.trained.update(out)
        r.trainings.update(new)
        r.cands.extend(new)
        r.stats.ran, r.stats.cached = r.stats.ran + st.ran, r.stats.cached + st.cached
        r.val = [row_of("tuned BV" if c == bv_id else f"seed {r.trainings[c]['seed']}",
                        _trials("qbv_int8", sim, rd, pick_seeds, policy=c), results) for c in r.cands]
        r.pick = choose([(v.successes, sum(v.contacts) / v.trials, v.trials) for v in r.val], TOLERANCE_PCT)
        if r.pick.index:
            break
    return r
