"""What learning on the robot buys (``experiments/online.toml``): perturbed robots, the frozen
table, and the board's learner after K episodes.

Each perturbed robot (a pseudo-reality: :func:`bvq.sim.realities.perturbed`, the board still
believing the nominal profile) runs, on the same ``trials`` unseen layouts: the classical BV
with its shipped gains, the frozen shipped table (int8, as exported), and the table the board's
fixed-point learner (:mod:`bvq.learn.online`) ends with after each K of ``episodes`` learning
episodes on training layouts (greedy on its int16 values, as the board decides with learning
paused, and with the wheel trim it learned). The nominal robot runs the same arms, as the
reference a loss is measured from.

**Learners** (``learners``, each one series of arms): ``trim`` learns the wheel trim only (the table
stays as exported), ``table`` the table only, ``table+trim`` both; ``+floor`` adds the Sharp
floors (:mod:`bvq.pipeline.sensor_floor`). The first is the one the
target is judged on; the plan names it before the run (the others are shown beside it).
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path

from bvq.errors import BvqError
from bvq.experiments import trials as tr
from bvq.experiments.quick import load_study
from bvq.experiments.registry import CALIBRATED_BV
from bvq.experiments.runner import policy_id
from bvq.learn import layouts
from bvq.pipeline.defaults import resolve_policy
from bvq.pipeline.policy import loads
from bvq.robot import robot_for
from bvq.settings import setting, to_dict
from bvq.sim.realities import perturbed

WHERE = "online study"
NOMINAL = "nominal"
BV, FROZEN = "classical_bv", "frozen"
#: the classical BV driven through the calibration the judged learner learned in 100 episodes
BV_CAL, CAL_K = "classical_bv+calibration", 100
#: learner name -> what it learns
LEARNERS = {"trim": {"table": False, "trim": True, "floor": False},
            "table": {"table": True, "trim": False, "floor": False},
            "table+trim": {"table": True, "trim": True, "floor": False},
            "trim+floor": {"table": False, "trim": True, "floor": True},
            "table+trim+floor": {"table": True, "trim": True, "floor": True}}


@dataclass(frozen=True)
class Learn:
    """The board's learner's settings (:func:`bvq.pipeline.learner.params`)."""

    alpha: float = setting(1 / 16, lo=0, hi=1, positive=True)
    gamma: float = setting(0.99, lo=0, hi=0.9999)
    epsilon: float = setting(0.05, lo=0, hi=1)
    zeros: bool = False  #: start from a zero table instead of the exported one


@dataclass(frozen=True)
class Study:
    robots: int = setting(10, lo=1, hi=100)  #: perturbed robots (pseudo-realities)
    robot_seed: int = setting(0, lo=0)
    harsh: float = setting(1.0, lo=0, hi=5)  #: scales every perturbation's spread
    episodes: tuple[int, ...] = setting((25, 100, 400), lo=1, hi=100_000)  #: K: learning episodes
    learn_seed: int = setting(0, lo=0)  #: draws the learning episodes' layouts and starts
    trials: int = setting(100, lo=2, hi=layouts.EVAL_STRIDE)
    eval_seed: int = setting(31, lo=0)
    scenario: str = "static"
    policy: str = ""  #: the start policy ("" = the shipped one)
    learn: Learn = field(default_factory=Learn)
    learners: tuple[str, ...] = setting(("table+trim",), choices=tuple(LEARNERS))  #: the first is judged


QUICK = {"robots": 2, "episodes": [3, 6], "trials": 3}


def arm(learner: str, k: int) -> str:
    """An arm's name: the learner and the episodes it learned."""
    return f"{learner} K={k}"


def load(data: dict, quick: bool) -> Study:
    """The study from a plan file's tables (``study = "online"`` already taken out)."""
    return load_study(Study(), data, quick, WHERE, QUICK, _validate)


def _validate(s: Study) -> Study:
    if not s.episodes or list(s.episodes) != sorted(set(s.episodes)):
        raise BvqError(f"{WHERE}: episodes must be a non-empty increasing list, got {list(s.episodes)}")
    if not s.learners or len(set(s.learners)) != len(s.learners):
        raise BvqError(f"{WHERE}: learners must be a non-empty list without repeats, got {list(s.learners)}")
    tr.sim_dict(s.scenario)
    return s


def _policy_text(s: Study) -> str:
    path = resolve_policy(s.policy or None)
    try:
        return Path(path).read_text()
    except OSError as e:
        raise BvqError(f"{WHERE}: policy: cannot read {path}: {e.strerror}") from None


def robots(s: Study) -> list[tuple[str, dict]]:
    """``(name, simulator overrides)``: the nominal robot first, then the perturbed ones."""
    return [(NOMINAL, {}), *perturbed(s.robots, s.robot_seed, s.harsh)]


def check(s: Study) -> None:
    """What can fail before a run creates its folder: the start policy and every robot."""
    jobs(s)


def slug(name: str) -> str:
    """A robot's name as a file name."""
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", name).strip("_")


@dataclass
class Jobs:
    trainings: dict[str, dict]  #: policy id -> learning spec
    texts: dict[str, str]  #: the start policy's id -> its text
    arms: dict[tuple[str, str], list[dict]]  #: (robot, arm) -> trials; arm BV, FROZEN or :func:`arm`


def jobs(s: Study) -> Jobs:
    text = _policy_text(s)
    policy = loads(text, where=s.policy or "the shipped policy")
    rdict = to_dict(robot_for(policy, None, f"{WHERE}: policy"))
    start = "file:" + hashlib.sha256(text.encode()).hexdigest()
    seeds = [layouts.eval_layout(s.eval_seed, i) for i in range(s.trials)]
    out = Jobs({}, {start: text}, {})
    for name, over in robots(s):
        sim = tr.sim_dict(s.scenario, over or None)
        out.arms[name, BV] = [tr.trial_spec("classical_bv", sim, x, x, None, rdict) for x in seeds]
        out.arms[name, FROZEN] = [tr.trial_spec("qbv_int8", sim, x, x, start, rdict) for x in seeds]
        for learner in s.learners:
            for k in s.episodes:
                spec = tr.online_spec(text, sim, rdict, k, s.learn_seed, _learn_kw(s, learner))
                pid = policy_id(tr.key_of(spec))
                out.trainings[pid] = spec
                out.arms[name, arm(learner, k)] = [tr.trial_spec("qbv_float", sim, x, x, pid, rdict) for x in seeds]
                if learner == s.learners[0] and k == CAL_K and _calibrates(learner):
                    out.arms[name, BV_CAL] = [tr.trial_spec(CALIBRATED_BV, sim, x, x, pid, rdict) for x in seeds]
    return out


def _calibrates(learner: str) -> bool:
    kw = LEARNERS[learner]
    return bool(kw.get("trim") or kw.get("floor"))


def _learn_kw(s: Study, learner: str) -> dict:
    return {"alpha": s.learn.alpha, "gamma": s.learn.gamma, "epsilon": s.learn.epsilon, "zeros": s.learn.zeros,
            **LEARNERS[learner]}
