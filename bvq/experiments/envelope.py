"""The envelope study (``experiments/envelope.toml``): what ``bvq train`` gives each robot of
the envelope (docs/robot.md), measured on unseen layouts.

For every profile in ``robots`` (a folder of robot TOMLs, read in name order) the fit of
:mod:`bvq.experiments.fit`: the BV tuned for it, the memory gate over that BV from every seed,
the exported controller chosen on validation layouts; then on ``trials`` unseen test layouts the
exported controller, the tuned BV, the BV with the shipped gains and every trained table (the
training seeds as replicates: their interquartile mean and its stratified bootstrap CI).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from bvq.errors import BvqError
from bvq.experiments.fit import Fit, FitPlan, fit
from bvq.experiments.quick import load_study
from bvq.experiments.runner import Cache
from bvq.learn import layouts
from bvq.robot import RobotProfile, load as load_robot
from bvq.settings import setting
from bvq.sim.config import check_robot_fits, load_config
from bvq.sim.units import FACTORS, narrowed

WHERE = "envelope study"
#: the smoke run's overrides (``bvq experiment --quick``) when the file has no [quick] table
QUICK = {"seeds": 2, "episodes": 20, "tune_trials": 3, "select_trials": 3, "trials": 4}


@dataclass(frozen=True)
class Study:
    robots: str = "robots"
    """The folder of robot profiles (``bvq robot envelope`` writes the envelope's), relative to
    the plan file's folder."""
    scenario: str = "static"
    seed: int = setting(0, lo=0)
    """The fit's outer seed: training seeds ``seed * 1000 + k``."""
    seeds: int = setting(5, lo=1, hi=64)
    episodes: int = setting(5000, lo=1)
    tune_trials: int = setting(60, lo=2, hi=layouts.EVAL_STRIDE // 2)
    select_trials: int = setting(100, lo=2, hi=layouts.EVAL_STRIDE // 2)
    trials: int = setting(500, lo=2, hi=layouts.EVAL_STRIDE)
    target_success: float = setting(0.95, lo=0, hi=1)
    target_contacts: float = setting(0.6, lo=0, hi=100)
    only: tuple[str, ...] = ()
    """The profiles of the folder to run, by file name without ``.toml`` (empty: all of them)."""
    randomize: int = setting(0, lo=0, hi=200)
    """``bvq train --randomize``: train the gate over this many drawn units of each profile
    (0: the profile's robot alone)."""
    randomize_parts: tuple[str, ...] = setting(FACTORS, choices=FACTORS)
    """``--randomize-parts``: the parts those units vary."""

    def fit_plan(self) -> FitPlan:
        # every seed at once (round_seeds 0): the study's seeds are its replicates
        return FitPlan(scenario=self.scenario, seeds=self.seeds, round_seeds=0, episodes=self.episodes,
                       tune_trials=self.tune_trials, select_trials=self.select_trials, test_trials=self.trials,
                       test_every_seed=True, randomize=self.randomize, parts=narrowed(self.randomize_parts))


def load(data: dict, quick: bool, base: Path) -> Study:
    """The study from a plan file's tables (``study = "envelope"`` already taken out); ``robots``
    is read relative to ``base``, the plan file's folder."""
    s = load_study(Study(), data, quick, WHERE, QUICK, _validate)
    return dataclasses.replace(s, robots=str(base / s.robots))


def _validate(s: Study) -> Study:
    load_config(s.scenario)  # an unknown scenario fails now
    return s


def profiles(s: Study) -> list[RobotProfile]:
    """Every profile of the folder, checked against the scenario's maze; one that cannot run
    names itself in one line."""
    folder = Path(s.robots)
    if not folder.is_dir():
        raise BvqError(f"{WHERE}: robots = {s.robots!r} is not a folder")
    files = sorted(folder.glob("*.toml"))
    if not files:
        raise BvqError(f"{WHERE}: robots = {s.robots!r} holds no *.toml profile")
    names = {f.stem for f in files}
    missing = [n for n in s.only if n not in names]
    if missing:
        raise BvqError(f"{WHERE}: only names {', '.join(map(repr, missing))}, not a profile of {s.robots!r}")
    if s.only:
        files = [f for f in files if f.stem in s.only]
    cfg = load_config(s.scenario)
    out = []
    for f in files:
        try:
            p = load_robot(f)
            check_robot_fits(cfg, p)
        except BvqError as e:
            raise BvqError(f"{WHERE}: {f}: {e}") from None
        out.append(p)
    return out


def check(s: Study) -> None:
    """What can fail before a run creates its folder: every profile."""
    profiles(s)


def run(s: Study, out: Path, executor, on_progress) -> list[tuple[RobotProfile, Fit]]:
    """Every profile's fit, through one cache in ``out/cache`` (a stopped run resumes)."""
    robots = profiles(s)
    cache = Cache(out / "cache")
    fits = []
    for i, p in enumerate(robots):
        if on_progress is not None:
            on_progress(i, len(robots))
        fits.append((p, fit(p, s.fit_plan(), s.seed, cache, executor)))
    if on_progress is not None:
        on_progress(len(robots), len(robots))
    return fits
