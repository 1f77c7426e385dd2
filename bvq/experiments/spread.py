"""The unit-spread study (``experiments/spread.toml``): what the spread of real parts costs the
classical BV and the memory gate, and what randomized training, calibration and the board's
online trim and floor win back (issue 22, items 5 and 6).

Units (:mod:`bvq.sim.units`) are drawn from the spread's testing range (E); the nominal robot runs
beside them. On ``trials`` unseen layouts each runs:

* ``BV``: the classical BV with the gains :mod:`bvq.experiments.fit` tunes for the profile;
* ``nominal s``: the memory gate over that BV trained on the nominal robot, seed ``s``;
* ``randomized s``: the same trained with ``--randomize train_units`` (the R range);
  with ``fit_seeds``, both are instead ``bvq train --seed s``'s exports (:func:`fits`);
* ``sharps s``: ``nominal s`` on the unit with its Sharps calibrated (each curve fitted from the
  unit's readings at the calibration's distances, through the board's ADC; on the nominal robot
  too, whose typical Sharps so read through a fitted curve instead of the datasheet's table), and
  ``calibrated s``: also its odometry calibrated (UMBmark in the simulator, ±``error_mm``);
* ``trim+floor s``: ``nominal s`` after ``online_episodes`` episodes of the board's wheel trim and
  Sharp floors (the table frozen), as docs/online.md's study; ``calibrated+trim+floor s``: the
  same on the ``calibrated s`` profile (every remedy bvq gives a user, one after the other), and
  ``calibrated+trim s``: the trim alone there (the floors left off, as ``bvq train --no-floor``).

And the odometry target (item 6): ``odometry_units`` units with only wheel and track errors (E),
the BV before and after ``bvq calibrate --odometry``'s fit. Runs in three stages through one
cache (the BV's tuning; the trainings and the trials; the online learning from the trained
tables), so a stopped run resumes.
"""

from __future__ import annotations

import hashlib
from dataclasses import asdict, dataclass, field, replace

import numpy as np
from scipy.optimize import curve_fit

from bvq.boards import target_of
from bvq.experiments import trials as tr
from bvq.experiments.fit import TEST_SEED, FitPlan, fit, tune_gains
from bvq.experiments.quick import load_study
from bvq.experiments.runner import Cache, Stats, policy_id, run_all
from bvq.learn import layouts
from bvq.pipeline import policy as pf
from bvq.pipeline import sharp
from bvq.robot import DEFAULT, from_dict
from bvq.settings import setting, to_dict
from bvq.sim.config import apply_overrides, load_config
from bvq.sim.realities import spread
from bvq.sim.square import Plan as OdoPlan
from bvq.sim.square import calibrate
from bvq.sim.units import FACTORS, Side, Unit, draw, narrowed

WHERE = "spread study"
NOMINAL = "nominal"
VARIANT = "memory-gate"
#: the distances `bvq calibrate` presents its target at by default (issue 22), cm
CAL_CM = (10.0, 15.0, 20.0, 30.0, 40.0, 50.0, 65.0, 80.0)
TRIM_FLOOR = {"alpha": 1 / 16, "gamma": 0.99, "epsilon": 0.05, "zeros": False, "table": False, "trim": True,
              "floor": True}
TRIM_ONLY = {**TRIM_FLOOR, "floor": False}
#: the online arms: name, on the calibrated profile?, what the board learns
ONLINE_ARMS = (("trim+floor", False, TRIM_FLOOR), ("calibrated+trim+floor", True, TRIM_FLOOR),
               ("calibrated+trim", True, TRIM_ONLY))


@dataclass(frozen=True)
class Study:
    units: int = setting(20, lo=1, hi=200)
    """Units drawn from the spread's testing range (E)."""
    unit_seed: int = setting(0, lo=0)
    factors: tuple[str, ...] = setting(FACTORS, choices=FACTORS)
    """The parts the units vary, drawn and trained on alike (the others nominal): e.g. only the
    Sharps' ``v80`` and ``span``, to see what a Sharp calibration wins without the wheels' errors."""
    train_units: int = setting(25, lo=1, hi=200)
    """``--randomize``: units of the training range (R) the randomized gate trains over."""
    seeds: int = setting(5, lo=1, hi=64)
    """Training seeds 0..seeds-1, each training both gates."""
    fit_seeds: int = setting(0, lo=0, hi=64)
    """0: each seed's gate is the one table trained from it. N: each seed is an outer seed of
    ``bvq train``, whose gate is the controller the fit exports (up to N training seeds in rounds,
    chosen on validation layouts of the nominal robot; perhaps the tuned BV itself)."""
    episodes: int = setting(5000, lo=1)
    trials: int = setting(200, lo=2, hi=layouts.EVAL_STRIDE)
    scenario: str = "static"
    train_scenario: str = ""
    """The scenario both gates train in ("": ``scenario``, which everything else runs in): e.g.
    ``noisy``, so that a table cannot key on exact readings."""
    tune_trials: int = setting(60, lo=2, hi=layouts.EVAL_STRIDE // 2)
    online_episodes: int = setting(25, lo=1, hi=10_000)
    odometry_units: int = setting(10, lo=0, hi=200)
    calibrate_each: int = setting(5, lo=1, hi=50)
    side_mm: float = setting(2000.0, lo=300, hi=10_000, unit="mm")
    error_mm: float = setting(5.0, lo=0, hi=100, unit="mm")


QUICK = {"units": 2, "seeds": 2, "episodes": 20, "trials": 3, "tune_trials": 2, "online_episodes": 2,
         "odometry_units": 1, "calibrate_each": 1, "side_mm": 800.0}


def load(data: dict, quick: bool) -> Study:
    """The study from a plan file's tables (``study = "spread"`` already taken out)."""
    return load_study(Study(), data, quick, WHERE, QUICK, _validate)


def _validate(s: Study) -> Study:
    load_config(s.scenario)
    load_config(s.train_scenario or s.scenario)
    return s


def check(s: Study) -> None:
    """What can fail before a run creates its folder: the scenario and every unit."""
    units(s)


def units(s: Study) -> list[tuple[str, dict, object]]:
    """(name, simulator overrides, unit): the nominal robot first, then the E units."""
    drawn = draw(s.units, s.unit_seed, "E", s.factors)
    named = spread(s.units, s.unit_seed, "E", s.factors)
    return [(NOMINAL, {}, None), *((n, o, u) for (n, o), u in zip(named, drawn))]


def odometry_varies(s: Study) -> bool:
    """Whether the units have wheel or track errors (else an odometry calibration has nothing to fix)."""
    return bool({"wheel", "track"} & set(s.factors))


def odometry_units(s: Study) -> list[tuple[str, dict]]:
    """Units with wheel and track errors only (E), for the odometry calibration's target."""
    return spread(s.odometry_units, s.unit_seed + 1, "E", ("wheel", "track"))


def fitted_curve(side: Side, target) -> dict:
    """The curve a calibration fits to this unit's readings: its true output at the calibration's
    distances through the board's ADC (a code's middle), fitted by ``V = a / (d + b) + c``."""
    cms = np.array(CAL_CM, dtype=float)
    full = target.vref_mv / 1000.0
    volts = [side.gain * sharp.voltage(d) + side.shift for d in cms]
    codes = [min(target.adc_max, max(0, target.adc_code(v))) for v in volts]
    read = np.array([(c + 0.5) * full / (target.adc_max + 1) for c in codes])
    t = sharp.TYPICAL
    (a, b, c), _ = curve_fit(lambda d, a, b, c: a / (d + b) + c, cms, read, p0=(t.a, t.b, t.c), maxfev=20000)
    return {"a": round(float(a), 6), "b": round(float(b), 6), "c": round(float(c), 6)}


def sharps_calibrated(robot, unit) -> dict:
    """``robot`` believing each of ``unit``'s Sharps' fitted curves (the profile's [sensors.*.curve])."""
    target = target_of(robot.board.name)
    s = robot.sensors
    sensors = replace(s, left=replace(s.left, curve=fitted_curve(unit.left, target)),
                      right=replace(s.right, curve=fitted_curve(unit.right, target)))
    return to_dict(replace(robot, sensors=sensors))


def odometry_calibrated(s: Study, robot, over: dict, seed: int):
    """``robot`` with ``bvq calibrate --odometry``'s fit on the simulated unit of ``over``."""
    cfg = apply_overrides(load_config(s.scenario), over)
    _, cal = calibrate(cfg, robot, OdoPlan(side_mm=s.side_mm, each=s.calibrate_each, error_mm=s.error_mm), seed)
    return cal


@dataclass
class Jobs:
    gains: dict
    trainings: dict[str, dict]  #: policy id -> training spec
    arms: dict[tuple[str, str], list[dict]]  #: (unit, arm) -> trials
    online: dict[str, dict]  #: the trim+floor learnings (stage 3), filled once the tables exist
    calibrated: dict[str, dict] = field(default_factory=dict)  #: unit -> its Sharps- and odometry-calibrated profile
    ids: dict[str, dict[int, str]] = field(default_factory=dict)  #: gate -> seed -> its policy id


def seeds_of(s: Study) -> list[int]:
    return list(range(s.seeds))


def trainings(s: Study, rd: dict, g: dict) -> tuple[dict[str, dict[int, str]], dict[str, dict]]:
    """Per gate ("nominal", "randomized"), per seed, its policy id; and every training spec by id."""
    ids: dict[str, dict[int, str]] = {"nominal": {}, "randomized": {}}
    specs = {}
    for seed in seeds_of(s):
        for gate, k in gates(s):
            spec = tr.training_spec(VARIANT, s.train_scenario or s.scenario, s.episodes, seed, rd, gains=g,
                                    randomize=k, factors=narrowed(s.factors) if k else None)
            ids[gate][seed] = policy_id(tr.key_of(spec))
            specs[ids[gate][seed]] = spec
    return ids, specs


def gates(s: Study) -> tuple[tuple[str, int], ...]:
    """The two gates and the units each trains over (0: the nominal robot)."""
    return ("nominal", 0), ("randomized", s.train_units)


def fits(s: Study, cache: Cache, executor, on_progress):
    """With ``fit_seeds``: each gate of each seed as ``bvq train --seed S [--randomize ...]`` exports
    it; per gate, per seed, its policy id, the policies' texts by id, and the jobs run."""
    ids: dict[str, dict[int, str]] = {"nominal": {}, "randomized": {}}
    texts, stats = {}, Stats()
    for seed in seeds_of(s):
        for gate, k in gates(s):
            plan = FitPlan(scenario=s.scenario, seeds=s.fit_seeds, episodes=s.episodes, tune_trials=s.tune_trials,
                           test_trials=s.trials, randomize=k, parts=narrowed(s.factors) if k else None,
                           train_scenario=s.train_scenario or None)
            got = fit(DEFAULT, plan, seed, cache, executor, lambda _stage, d, t: on_progress and on_progress(d, t))
            text = pf.dumps(got.policy)
            ids[gate][seed] = "file:" + hashlib.sha256(text.encode()).hexdigest()
            texts[ids[gate][seed]] = text
            stats.ran, stats.cached = stats.ran + got.ran, stats.cached + got.cached
    return ids, texts, stats


def stage1(s: Study, cache: Cache, executor, on_progress):
    """The BV's gains for the profile, as ``bvq train`` tunes them, and the stage's run stats."""
    plan = FitPlan(scenario=s.scenario, tune_trials=s.tune_trials)
    sim = tr.sim_dict(s.scenario)
    gains, _, stats = tune_gains(to_dict(DEFAULT), sim, plan, cache, executor, on_progress)
    return asdict(gains), stats


def jobs(s: Study, g: dict, fitted: dict[str, dict[int, str]] | None = None) -> Jobs:
    """Stage 2: every training and every trial that needs no online learning (``fitted``: the
    gates' policy ids when :func:`fits` made them, which then need no training)."""
    rd = to_dict(DEFAULT)
    ids, specs = (fitted, {}) if fitted else trainings(s, rd, g)
    seeds = [layouts.eval_layout(TEST_SEED, i) for i in range(s.trials)]
    out = Jobs(g, specs, {}, {}, ids=ids)

    def trials(ctrl, sim, robot, pid=None, gains=None):
        return [tr.trial_spec(ctrl, sim, x, x, pid, robot, gains=gains) for x in seeds]

    for k, (name, over, unit) in enumerate(units(s)):
        sim = tr.sim_dict(s.scenario, over or None)
        out.arms[name, "BV"] = trials("classical_bv", sim, rd, gains=g)
        # the nominal robot calibrated too: what the fit itself costs a unit that needs none
        sharps = sharps_calibrated(DEFAULT, unit if unit is not None else Unit())
        both = None
        if unit is not None and odometry_varies(s):
            both = out.calibrated[name] = to_dict(odometry_calibrated(s, from_dict(sharps), over, k))
        out.arms[name, "BV sharps"] = trials("classical_bv", sim, sharps, gains=g)
        for seed in seeds_of(s):
            nom, ran = ids["nominal"][seed], ids["randomized"][seed]
            out.arms[name, f"nominal {seed}"] = trials("qbv_int8", sim, rd, nom)
            out.arms[name, f"randomized {seed}"] = trials("qbv_int8", sim, rd, ran)
            out.arms[name, f"sharps {seed}"] = trials("qbv_int8", sim, sharps, nom)
            if both is not None:
                out.arms[name, f"calibrated {seed}"] = trials("qbv_int8", sim, both, nom)
    for k, (name, over) in enumerate(odometry_units(s)):
        sim = tr.sim_dict(s.scenario, over)
        cal = to_dict(odometry_calibrated(s, DEFAULT, over, 1000 + k))
        out.arms["odo " + name, "BV"] = trials("classical_bv", sim, rd, gains=g)
        out.arms["odo " + name, "BV calibrated"] = trials("classical_bv", sim, cal, gains=g)
    return out


def online(s: Study, j: Jobs, texts: dict[str, str]) -> None:
    """Stage 3: the trim+floor learning from each nominal table on each unit, and its trials; and
    the same on the unit's calibrated profile, with and without the floors (:data:`ONLINE_ARMS`)."""
    rd = to_dict(DEFAULT)
    seeds = [layouts.eval_layout(TEST_SEED, i) for i in range(s.trials)]
    nominal = j.ids["nominal"]
    for name, over, _ in units(s):
        sim = tr.sim_dict(s.scenario, over or None)
        arms = [(a, j.calibrated[name] if cal else rd, learn) for a, cal, learn in ONLINE_ARMS
                if not cal or name in j.calibrated]
        for seed in seeds_of(s):
            for arm, robot, learn in arms:
                spec = tr.online_spec(texts[nominal[seed]], sim, robot, s.online_episodes, seed, learn)
                pid = policy_id(tr.key_of(spec))
                j.online[pid] = spec
                j.arms[name, f"{arm} {seed}"] = [tr.trial_spec("qbv_float", sim, x, x, pid, robot) for x in seeds]


def run(s: Study, out, executor, on_progress) -> tuple[Jobs, dict, dict]:
    """All three stages through ``out/cache``; returns the jobs, every trial's result and the
    jobs run and taken from the cache over the three stages."""
    cache = Cache(out / "cache")
    g, st1 = stage1(s, cache, executor, on_progress)
    fitted, texts, st0 = fits(s, cache, executor, on_progress) if s.fit_seeds else (None, {}, Stats())
    j = jobs(s, g, fitted)
    results, trained, st2 = run_all(j.trainings, [x for v in j.arms.values() for x in v], cache, executor, on_progress,
                                    texts)
    texts = {**texts, **{pid: res["policy"] for pid, res in trained.items()}}
    online(s, j, texts)
    staged = tuple(a for a, _, _ in ONLINE_ARMS)
    more, _, st3 = run_all(j.online, [x for k, v in j.arms.items() if k[1].startswith(staged) for x in v],
                           cache, executor, on_progress, texts)
    ran, cached = st0.ran + st1.ran + st2.ran + st3.ran, st0.cached + st1.cached + st2.cached + st3.cached
    return j, {**results, **more}, {"ran": ran, "cached": cached, "jobs": ran + cached}
