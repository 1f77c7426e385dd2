"""Turn an experiment :class:`~bvq.experiments.config.Plan` into training and trial specs.

Seeds: trial ``i`` of every scenario uses layout *and* world seed
``layouts.eval_layout(plan.eval_seed, i)``, for every controller: the same layouts, starts,
goals, mover paths and noise draws (paired comparisons), and never a training layout.

Generalization: the paper variant trains on one layout, ``layouts.train_layout(seed)``. "Seen"
trials replay that layout with fresh world seeds (start jitter, sensor timing and noise);
"unseen" trials use ``unseen_layouts`` evaluation layouts, ``trials_per_layout`` each.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from bvq.errors import BvqError
from bvq.experiments import trials as tr
from bvq.experiments.config import Plan
from bvq.experiments.registry import NEEDS_POLICY
from bvq.experiments.runner import policy_id
from bvq.learn import layouts, trainlog
from bvq.learn.variants import get_variant
from bvq.pipeline.policy import Policy, loads
from bvq.robot import RobotProfile, load, robot_for
from bvq.settings import to_dict


@dataclass(frozen=True)
class Job:
    tag: tuple  #: where the result goes in the report, e.g. ("main", "static", "astar", 3)
    spec: dict


@dataclass
class Jobs:
    trainings: dict[str, dict]  #: policy id -> training spec
    policy_texts: dict[str, str]  #: policy id -> policy file text (given, not trained)
    policy: str  #: the id every Q-BV trial uses
    jobs: list[Job]
    log_text: str | None  #: the given policy's training log, if any
    robot: RobotProfile  #: the robot every trial simulates


def _read(path: str, key: str) -> str:
    try:
        return Path(path).read_text()
    except OSError as e:
        raise BvqError(f"experiment config: {key}: cannot read {path}: {e.strerror}") from None
    except UnicodeDecodeError:
        raise BvqError(f"experiment config: {key}: {path} is not UTF-8 text") from None


def _sim(key: str, scenario: str, overrides: dict) -> dict:
    """A scenario's resolved config; a bad scenario or value names the plan key that asked for it."""
    try:
        return tr.sim_dict(scenario, overrides)
    except BvqError as e:
        raise BvqError(f"experiment config: {key}: {e}") from None


def _check_log(text: str, path: str) -> None:
    """A given training log must be one (Table 1 and Fig. 1 read its columns by name)."""
    try:
        trainlog.from_csv(text)
    except ValueError as e:
        raise BvqError(f"experiment config: training.log: {path}: {e}") from None


def build(plan: Plan) -> Jobs:
    """Every job of the plan; reads and checks the given policy and log, so a bad plan fails here,
    before a run creates its output folder."""
    robot = _robot(plan)
    rdict = to_dict(robot)
    src = _policy(plan, rdict)

    def trial(ctrl: str, sim: dict, seed: int, layout_seed: int, record: bool = False) -> dict:
        return tr.trial_spec(ctrl, sim, seed, layout_seed, src.pid if ctrl in NEEDS_POLICY else None,
                             rdict, record)

    sims = {s: _sim("scenarios", s, {}) for s in plan.scenarios}
    reps = _replicates(plan, rdict)
    src.trainings.update(reps.values())
    jobs = [*_main_jobs(plan, sims, trial), *_sweep_jobs(plan, trial), *_gen_jobs(plan, trial),
            *_figure_jobs(plan, sims, trial), *_replicate_jobs(plan, sims, rdict, reps)]
    if src.given is not None:
        for dt in sorted({j.spec["sim"]["dt_s"] for j in jobs if j.spec["policy"]}):
            src.given.require_tick(dt, "this experiment", f"give a training.policy trained at {1e3 * dt:g} ms "
                                                          "(or none, to train it here)")
    return Jobs(src.trainings, src.texts, src.pid, jobs, src.log_text, robot)


@dataclass
class _Source:
    """Where the Q-BV's policy comes from: a training here, or a given file (``given``) and its log."""

    pid: str
    trainings: dict[str, dict]  #: policy id -> training spec
    texts: dict[str, str]  #: policy id -> the given file's text
    log_text: str | None = None
    given: Policy | None = None


def _policy(plan: Plan, rdict: dict) -> _Source:
    """The training spec, or the given policy (read, checked against the plan's robot) with its log."""
    t = plan.training
    if not t.policy:
        get_variant(t.variant)  # an unknown one fails now, not in the training worker
        spec = tr.training_spec(t.variant, t.scenario, t.episodes, t.seed, rdict)
        pid = policy_id(tr.key_of(spec))
        return _Source(pid, {pid: spec}, {})
    text = _read(t.policy, "training.policy")
    given = loads(text, where=t.policy)
    robot_for(given, plan.robot or None, f"experiment config: training.policy {t.policy}")
    pid = "file:" + hashlib.sha256(text.encode()).hexdigest()
    log_text = None
    if t.log:
        log_text = _read(t.log, "training.log")
        _check_log(log_text, t.log)
    return _Source(pid, {}, {pid: text}, log_text, given)


Trial = Callable[..., dict]  #: (controller, sim, seed, layout seed, record=False) -> trial spec


def _main_jobs(plan: Plan, sims: dict[str, dict], trial: Trial) -> list[Job]:
    out = []
    for scen in plan.scenarios:
        for ctrl in plan.controllers:
            for i in range(plan.trials):
                s = layouts.eval_layout(plan.eval_seed, i)
                out.append(Job(("main", scen, ctrl, i), trial(ctrl, sims[scen], s, s)))
    return out


def _replicates(plan: Plan, rdict: dict) -> dict[int, tuple[str, dict]]:
    """Training seed -> (policy id, training spec) of every replicate (none for one seed)."""
    t = plan.training
    if t.replicates < 2:
        return {}
    specs = {seed: tr.training_spec(t.variant, t.scenario, t.episodes, seed, rdict)
             for seed in range(t.seed, t.seed + t.replicates)}
    return {seed: (policy_id(tr.key_of(spec)), spec) for seed, spec in specs.items()}


def _replicate_jobs(plan: Plan, sims: dict[str, dict], rdict: dict, reps: dict[int, tuple[str, dict]]) -> list[Job]:
    """Every training seed's table on the main trials, tagged ``("rep", scenario, controller, seed,
    i)``; seed ``training.seed``'s are the main jobs' specs (the runner runs a spec once)."""
    out = []
    for seed, (pid, _) in reps.items():
        for scen in plan.scenarios:
            for ctrl in (c for c in plan.controllers if c in NEEDS_POLICY):
                for i in range(plan.trials):
                    s = layouts.eval_layout(plan.eval_seed, i)
                    out.append(Job(("rep", scen, ctrl, seed, i), tr.trial_spec(ctrl, sims[scen], s, s, pid, rdict)))
    return out


def _sweep_jobs(plan: Plan, trial: Trial) -> list[Job]:
    ns = plan.noise_sweep
    out = []
    for level in ns.levels_pct:
        sim = _sim("noise_sweep", ns.scenario, {"sensor": {"noise_pct": float(level)}})
        for ctrl in ns.controllers:
            for i in range(plan.sweep_trials):
                s = layouts.eval_layout(plan.eval_seed, i)
                out.append(Job(("sweep", float(level), ctrl, i), trial(ctrl, sim, s, s)))
    return out


def _gen_jobs(plan: Plan, trial: Trial) -> list[Job]:
    g, t = plan.generalization, plan.training
    gsim = _sim("training.scenario", t.scenario, {})
    seen = layouts.train_layout(t.seed)
    out = []
    try:
        for ctrl in g.controllers:
            for i in range(g.seen_trials):
                out.append(Job(("gen", "seen", ctrl, 0, i),
                               trial(ctrl, gsim, layouts.eval_layout(g.eval_seed, 1000 + i), seen)))
            for k in range(g.unseen_layouts):
                lay = layouts.eval_layout(g.eval_seed, k)
                for i in range(g.trials_per_layout):
                    out.append(Job(("gen", "unseen", ctrl, k, i),
                                   trial(ctrl, gsim, layouts.eval_layout(g.eval_seed, 2000 + k * 1000 + i), lay)))
    except BvqError as e:  # seen trials start at layout 1000, unseen layout k's at 2000 + 1000 k
        raise BvqError(f"experiment config: generalization ({g.seen_trials} seen trials, {g.unseen_layouts} unseen "
                       f"layouts x {g.trials_per_layout}): {e}") from None
    return out


def _figure_jobs(plan: Plan, sims: dict[str, dict], trial: Trial) -> list[Job]:
    """The recorded trials Fig. 2 (dynamic) and Fig. 4 (corridor) draw, if the plan runs that scenario."""
    f = plan.figures
    out = []
    for fig, scen, ctrls, idx in (("fig2", "dynamic", f.dynamic_controllers, f.dynamic_trials),
                                  ("fig4", "corridor", f.corridor_controllers, f.corridor_trials)):
        if scen in sims:
            for ctrl in ctrls:
                for i in idx:
                    s = layouts.eval_layout(plan.eval_seed, i)
                    out.append(Job((fig, ctrl, i), trial(ctrl, sims[scen], s, s, record=True)))
    return out


def _robot(plan: Plan) -> RobotProfile:
    """The plan's robot profile (a bad one names the plan key)."""
    try:
        return load(plan.robot or None)
    except BvqError as e:
        raise BvqError(f"experiment config: robot: {e}") from None
