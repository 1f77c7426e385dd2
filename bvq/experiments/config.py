"""The experiment plan (``experiments/paper.toml``): which controllers, scenarios and trials.

Everything a run does is decided here and passed on explicitly; a ``[quick]`` table holds
overrides for the smoke run (``bvq experiment --quick``). The file is read by the same loader as
the simulator's and the robot's (:func:`bvq.settings.apply`): unknown keys and wrong types fail
with one line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from bvq import tomlfile
from bvq.errors import BvqError
from bvq.settings import apply
from bvq.experiments import adapt, envelope, geometry, multi, spread
from bvq.experiments.registry import LABELS
from bvq.learn.variants import DEFAULT_VARIANT

#: every controller name the registry knows
CONTROLLERS = tuple(LABELS)


@dataclass(frozen=True)
class Training:
    variant: str = DEFAULT_VARIANT  #: bvq.learn.variants name; the shipped one, as experiments/paper.toml
    episodes: int = 5000
    seed: int = 0  #: training seed; the single training layout is layouts.train_layout(seed)
    replicates: int = 1
    """Training seeds ``seed .. seed + replicates - 1``, each measured on the main scenarios'
    trials (``replicates.csv``: the seeds' IQM and bootstrap CI); every other table is ``seed``'s."""
    scenario: str = "static"
    policy: str = ""  #: a policy file to use instead of training ("" = train here)
    log: str = ""  #: its training log CSV (for Table 1), when ``policy`` is given


@dataclass(frozen=True)
class NoiseSweep:
    levels_pct: tuple[float, ...] = (0.0, 2.0, 4.0, 6.0, 8.0, 10.0)
    controllers: tuple[str, ...] = ("classical_bv", "qbv_int8", "wall_follow")
    scenario: str = "static"
    trials: int = 0  #: 0 = the plan's ``trials``


@dataclass(frozen=True)
class Generalization:
    unseen_layouts: int = 5
    trials_per_layout: int = 20
    seen_trials: int = 100
    controllers: tuple[str, ...] = ("qbv_int8", "classical_bv")
    eval_seed: int = 7  #: evaluation-layout seed of the unseen layouts (disjoint from training)


@dataclass(frozen=True)
class Figures:
    dynamic_trials: tuple[int, ...] = (0, 1)  #: trial indices drawn in Fig. 2
    dynamic_controllers: tuple[str, ...] = ("qbv_int8", "classical_bv", "dwa")
    corridor_trials: tuple[int, ...] = (0, 1, 2)  #: trial indices drawn in Fig. 4
    corridor_controllers: tuple[str, ...] = ("qbv_int8", "potential_fields")


@dataclass(frozen=True)
class Plan:
    trials: int = 100
    eval_seed: int = 1  #: trial i uses layout and world seed layouts.eval_layout(eval_seed, i)
    controllers: tuple[str, ...] = CONTROLLERS
    scenarios: tuple[str, ...] = ("static", "dynamic", "noisy", "corridor")
    robot: str = ""  #: a robot profile (robot.toml) to run; "" = the shipped robot
    training: Training = field(default_factory=Training)
    noise_sweep: NoiseSweep = field(default_factory=NoiseSweep)
    generalization: Generalization = field(default_factory=Generalization)
    figures: Figures = field(default_factory=Figures)

    @property
    def sweep_trials(self) -> int:
        return self.noise_sweep.trials or self.trials


WHERE = "experiment config"  #: how an error names the file


def _fail(msg: str) -> None:
    raise BvqError(f"{WHERE}: {msg}")


def validate(plan: Plan) -> Plan:
    """The whole plan, before a run creates anything: every error is one line naming the key."""
    lists = {"controllers": plan.controllers, "noise_sweep.controllers": plan.noise_sweep.controllers,
             "generalization.controllers": plan.generalization.controllers,
             "figures.dynamic_controllers": plan.figures.dynamic_controllers,
             "figures.corridor_controllers": plan.figures.corridor_controllers}
    for key, names in lists.items():
        for n in names:
            if n not in CONTROLLERS:
                _fail(f"{key}: unknown controller {n!r} (choose from {', '.join(CONTROLLERS)})")
    for key, names in (*lists.items(), ("scenarios", plan.scenarios)):
        dup = next((n for i, n in enumerate(names) if n in names[:i]), None)
        if dup is not None:
            _fail(f"{key}: {dup!r} is listed twice")
    for key in ("controllers", "scenarios"):
        if not getattr(plan, key):
            _fail(f"{key} is empty: name at least one")
    if plan.trials < 2:
        _fail("trials must be at least 2 (the t-tests need two values per group)")
    g, t = plan.generalization, plan.training
    for key, n in (("noise_sweep.trials", plan.noise_sweep.trials), ("generalization.seen_trials", g.seen_trials)):
        if n != 0 and n < 2:
            _fail(f"{key} must be 0 or at least 2 (a confidence interval needs two values), got {n}")
    if t.episodes < 1:
        _fail("training.episodes must be at least 1")
    if t.seed < 0:
        _fail(f"training.seed must be >= 0, got {t.seed}")
    if not 1 <= t.replicates <= 64:
        _fail(f"training.replicates must be 1..64, got {t.replicates}")
    if t.replicates > 1 and t.policy:
        _fail("training.replicates needs training here (a given training.policy is one table)")
    if t.log and not t.policy:
        _fail("training.log needs training.policy (it is that policy's training log)")
    if g.unseen_layouts < 1 or g.trials_per_layout < 1:
        _fail("generalization needs at least one unseen layout and trial")
    for key, seed in (("eval_seed", plan.eval_seed), ("generalization.eval_seed", g.eval_seed)):
        if seed < 0:  # an absurdly large one fails when the plan's layouts are drawn, still before any work
            _fail(f"{key} must be >= 0, got {seed}")
    for i in plan.figures.dynamic_trials + plan.figures.corridor_trials:
        if not 0 <= i < plan.trials:
            _fail(f"figure trial {i} is outside 0..{plan.trials - 1}")
    return plan


def overridden(data: dict, settings: dict[str, object]) -> dict:
    """``data`` with each ``{"a.b": value}`` of ``settings`` set (a dotted key reaches into tables:
    ``quick.trials``); the plan's own checks then judge the keys and values, as in a file."""
    out = dict(data)
    for key, value in settings.items():
        *tables, name = key.split(".")
        node = out
        for t in tables:
            inner = node.get(t, {})
            if not isinstance(inner, dict):
                _fail(f"--set {key}: {t} is not a [table]")
            node[t] = node = dict(inner)
        node[name] = value
    return out


def load_plan(path: str | Path | None, quick: bool = False, settings: dict[str, object] | None = None):
    """The plan from a TOML file (or the built-in defaults), with ``settings`` (``--set``) over
    the file's and ``[quick]`` applied if asked.
    A ``[quick]`` table is checked (keys and types) even when not used, so a typo shows at once.
    A file with ``study = "geometry"``, ``"online"``, ``"envelope"``, ``"multi"`` or ``"spread"`` is that
    study's plan instead (:mod:`bvq.experiments.geometry`, :mod:`bvq.experiments.adapt`,
    :mod:`bvq.experiments.envelope`, :mod:`bvq.experiments.multi`, :mod:`bvq.experiments.spread`)."""
    data: dict = {}
    if path is not None:
        data = tomlfile.read(path, WHERE)
    data = overridden(data, settings or {})
    study = data.pop("study", "paper")
    if study == "geometry":
        return geometry.load(data, quick)
    if study == "online":
        return adapt.load(data, quick)
    if study == "envelope":
        return envelope.load(data, quick, Path(path).parent if path is not None else Path.cwd())
    if study == "multi":
        return multi.load(data, quick)
    if study == "spread":
        return spread.load(data, quick)
    if study != "paper":
        _fail(f"study must be 'paper', 'geometry', 'online', 'envelope', 'multi' or 'spread', got {study!r}")
    quick_data = data.pop("quick", {})
    if not isinstance(quick_data, dict):
        _fail("quick must be a [table]")
    plan = apply(Plan(), data, WHERE)
    quick_plan = validate(apply(plan, quick_data or QUICK, WHERE, "quick."))
    return quick_plan if quick else validate(plan)


#: the smoke run's overrides when the file has no [quick] table
QUICK: dict = {
    "trials": 3,
    "training": {"episodes": 60},
    "noise_sweep": {"levels_pct": [0.0, 10.0]},
    "generalization": {"unseen_layouts": 2, "trials_per_layout": 2, "seen_trials": 2},
    "figures": {"dynamic_trials": [0], "corridor_trials": [0]},
}
