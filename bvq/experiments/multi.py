"""The multi-robot study (``experiments/multi.toml``): does learning pay with several robots?

``robots`` robots learn together in ``train_scenario`` (a new layout of the training range every
episode) for every arm of ``arms`` (:data:`bvq.experiments.arena_trials.ARMS`: independent
tables or one shared table, each robot's own reward or the team's), from ``seeds`` training
seeds; then on ``trials`` unseen layouts (``eval_layout(eval_seed, i)``, world seed the same) of
every scenario in ``scenarios`` the learned int8 tables and N classical BVs drive the same
arenas. Figures per robot-episode: success, robot-robot contacts, other contacts (walls and
obstacles); the seeds are the learned arms' replicates (IQM and a stratified bootstrap CI),
the BV's CI is over the trials. Resumable (``out/cache``), parallel, Dask like the others.
"""

from __future__ import annotations

from dataclasses import dataclass

from bvq.errors import BvqError
from bvq.experiments import arena_trials as at
from bvq.experiments.quick import load_study
from bvq.experiments.runner import policy_id
from bvq.experiments.trials import key_of
from bvq.learn import layouts
from bvq.robot import DEFAULT
from bvq.settings import setting, to_dict
from bvq.sim.arena import arena_scenario

WHERE = "multi study"
QUICK = {"robots": 2, "seeds": 2, "episodes": 4, "trials": 2}


@dataclass(frozen=True)
class Study:
    robots: int = setting(4, lo=2, hi=8)
    train_scenario: str = "static"
    scenarios: tuple[str, ...] = ("static", "swap", "crossing")
    arms: tuple[str, ...] = ("independent", "shared", "shared-team")
    seed: int = setting(0, lo=0)
    """Training seeds ``seed * 1000 + k`` for k < seeds."""
    seeds: int = setting(5, lo=1, hi=64)
    episodes: int = setting(600, lo=1)
    trials: int = setting(40, lo=2, hi=layouts.EVAL_STRIDE)
    eval_seed: int = setting(30, lo=0)


def load(data: dict, quick: bool) -> Study:
    return load_study(Study(), data, quick, WHERE, QUICK, _validate)


def _validate(s: Study) -> Study:
    for name in (s.train_scenario, *s.scenarios):
        try:
            arena_scenario(name, s.robots)
        except BvqError as e:
            raise BvqError(f"{WHERE}: {e}") from None
    for key, names in (("scenarios", s.scenarios), ("arms", s.arms)):
        if not names:
            raise BvqError(f"{WHERE}: {key} is empty: name at least one")
        dup = next((x for i, x in enumerate(names) if x in names[:i]), None)
        if dup is not None:
            raise BvqError(f"{WHERE}: {key}: {dup!r} is listed twice")
    for arm in s.arms:
        if arm not in at.ARMS:
            raise BvqError(f"{WHERE}: arms: unknown arm {arm!r} (choose from {', '.join(at.ARMS)})")
    return s


def check(s: Study) -> None:
    """What can fail before a run creates its folder: every scenario's arena is drawn once."""
    from bvq.sim.arena import Arena  # deferred: pymunk; loading a plan needs none of it

    for name in (s.train_scenario, *s.scenarios):
        try:
            Arena(*arena_scenario(name, s.robots)).placed(layouts.eval_layout(s.eval_seed, 0))
        except BvqError as e:
            raise BvqError(f"{WHERE}: {name}: {e}") from None


@dataclass
class Jobs:
    trainings: dict[str, dict]  #: policy id -> arena training spec
    pids: dict[str, list[str]]  #: arm -> its seeds' policy ids
    trials: dict[tuple[str, str, int], list[dict]]  #: (scenario, arm or "classical_bv", seed index) -> trials


def jobs(s: Study) -> Jobs:
    robot = to_dict(DEFAULT)
    trainings, pids = {}, {}
    for arm in s.arms:
        pids[arm] = []
        for k in range(s.seeds):
            spec = at.training_spec(arm, s.train_scenario, s.robots, s.episodes, s.seed * 1000 + k, robot)
            pid = policy_id(key_of(spec))
            trainings[pid] = spec
            pids[arm].append(pid)
    trials: dict[tuple[str, str, int], list[dict]] = {}
    for scenario in s.scenarios:
        seeds = [layouts.eval_layout(s.eval_seed, i) for i in range(s.trials)]
        trials[(scenario, at.BASELINE, 0)] = [at.trial_spec(at.BASELINE, scenario, s.robots, x, x, None, robot)
                                             for x in seeds]
        for arm in s.arms:
            for k, pid in enumerate(pids[arm]):
                trials[(scenario, arm, k)] = [at.trial_spec(at.LEARNED, scenario, s.robots, x, x, pid, robot)
                                              for x in seeds]
    return Jobs(trainings, pids, trials)
