"""The sensing-geometry study (``experiments/geometry.toml``): where should the two sensors look?

For every geometry (mount and look angle +-theta, beam a ray or a cone) the same three steps,
so that no geometry gets a better-tuned baseline or a luckier table than another:

1. the classical BV's gains are searched over one grid on *validation* layouts;
2. each learned variant is trained from every training seed, and each seed's int8 table is
   run on the same validation layouts;
3. the chosen gains and the chosen table (rule: :func:`choose`) run on ``trials`` unseen
   *test* layouts, with the BV's shipped gains beside them for reference.

Validation layouts are ``eval_layout(validation_seed, i)``, test layouts
``eval_layout(eval_seed, i)``: both outside the training range and disjoint from each other.
The geometry the study recommends is chosen on validation numbers too (:func:`recommend`), so
its test p-value is not the best of eight draws. Every job goes through the paper experiment's
cached runner (resumable, local or on a Dask cluster).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

from bvq.errors import BvqError
from bvq.experiments import trials as tr
from bvq.experiments.quick import load_study
from bvq.experiments.runner import policy_id
from bvq.learn import layouts
from bvq.learn.variants import get_variant
from bvq.robot import load as load_robot
from bvq.robot.profile import validate
from bvq.settings import apply, check_ranges, setting, to_dict


@dataclass(frozen=True)
class GainGrid:
    """The classical BV's gain search (the grid of ``experiments/bv_gains.py``; its shipped gains
    are one point of it, so a re-tuned BV is never worse on validation than the shipped one)."""

    base: tuple[float, ...] = setting((0.5, 0.8, 1.0), lo=0, hi=1)
    k_inh: tuple[float, ...] = setting((1.8, 2.6, 3.6), lo=0, hi=10)
    k_goal: tuple[float, ...] = setting((0.05, 0.1, 0.2), lo=0, hi=1)
    range_mm: tuple[int, ...] = setting((600, 800), lo=100, hi=800)

    def points(self) -> list[dict]:
        keys = ("base", "k_inh", "k_goal", "range_mm")
        return [dict(zip(keys, v)) for v in itertools.product(*(getattr(self, k) for k in keys))]


@dataclass(frozen=True)
class Study:
    angles_deg: tuple[float, ...] = setting((15.0, 30.0, 45.0, 60.0), lo=0, hi=90)
    """Each sensor mounted at and looking at +-angle (left +, right -)."""
    beams: tuple[str, ...] = setting(("ray", "cone"), choices=("ray", "cone"))
    cone_deg: float = setting(30.0, lo=1, hi=120, unit="deg")
    cone_rays: int = setting(5, lo=1, hi=15)
    variants: tuple[str, ...] = ("memory-gate",)
    seeds: tuple[int, ...] = setting((0, 1, 2, 3), lo=0)
    episodes: int = setting(5000, lo=1)
    scenario: str = "static"
    validation_trials: int = setting(60, lo=2, hi=layouts.EVAL_STRIDE)
    validation_seed: int = setting(20, lo=0)
    trials: int = setting(500, lo=2, hi=layouts.EVAL_STRIDE)
    eval_seed: int = setting(21, lo=0)
    screen_trials: int = setting(0, lo=0, hi=layouts.EVAL_STRIDE)
    """> 0: only the recommended geometry runs all ``trials`` test layouts, the others the first
    ``screen_trials`` of them (the issue's "screen on fewer layouts, confirm the best on all")."""
    tolerance_pct: float = setting(1.0, lo=0, hi=100)
    """:func:`choose`: candidates within this many points of the best validation success."""
    robot: str = ""  #: the robot profile the geometries are laid over ("" = the shipped robot)
    gains: GainGrid = field(default_factory=GainGrid)


WHERE = "geometry study"

#: the smoke run's overrides (``bvq experiment --quick``) when the file has no [quick] table
QUICK = {"angles_deg": [15.0, 45.0], "seeds": [0, 1], "episodes": 40, "validation_trials": 3, "trials": 4,
         "gains": {"base": [0.8], "k_inh": [1.8, 3.6], "k_goal": [0.1], "range_mm": [600]}}


def load(data: dict, quick: bool) -> Study:
    """The study from a plan file's tables (``study = "geometry"`` already taken out)."""
    return load_study(Study(), data, quick, WHERE, QUICK, _validate)


def _validate(s: Study) -> Study:
    for key in ("angles_deg", "beams", "variants", "seeds"):
        vals = getattr(s, key)
        if not vals:
            raise BvqError(f"{WHERE}: {key} is empty: name at least one")
        if len(set(vals)) != len(vals):
            raise BvqError(f"{WHERE}: {key} lists a value twice")
    for v in s.variants:
        try:
            get_variant(v)
        except BvqError as e:
            raise BvqError(f"{WHERE}: variants: {e}") from None
    if s.validation_seed == s.eval_seed:
        raise BvqError(f"{WHERE}: validation_seed and eval_seed are both {s.eval_seed}: the test layouts "
                       "would be the layouts the gains and tables were chosen on")
    if not s.gains.points():
        raise BvqError(f"{WHERE}: gains: every list needs at least one value")
    tr.sim_dict(s.scenario)  # an unknown scenario fails now
    return s


@dataclass(frozen=True)
class Geometry:
    gid: str  #: "ray-45", "cone-30"
    beam: str
    angle: float
    robot: dict  #: the full robot profile, as a trial spec carries it


def geometries(s: Study) -> list[Geometry]:
    """Every (beam, angle) as a checked robot profile; one that cannot be built names itself."""
    try:
        base = load_robot(s.robot or None)
    except BvqError as e:
        raise BvqError(f"{WHERE}: robot: {e}") from None
    out = []
    for beam, a in itertools.product(s.beams, s.angles_deg):
        over = {"beam": beam, "cone_deg": s.cone_deg, "cone_rays": s.cone_rays,
                "left": {"mount_deg": a, "look_deg": a}, "right": {"mount_deg": -a, "look_deg": -a}}
        gid = f"{beam}-{a:g}"
        robot = validate(check_ranges(apply(base, {"sensors": over}, f"{WHERE}: {gid}"), f"{WHERE}: {gid}"))
        out.append(Geometry(gid, beam, float(a), to_dict(robot)))
    return out


def check(s: Study) -> None:
    """What can fail before a run creates its folder: every geometry's robot."""
    geometries(s)


@dataclass(frozen=True)
class Choice:
    index: int  #: into the candidates
    success: float  #: validation success rate
    contacts: float  #: validation contacts per episode


def choose(rows: list[tuple[int, float, int]], tolerance_pct: float) -> Choice:
    """The candidate to keep, from ``(successes, contacts per episode, episodes)`` over the same
    validation layouts: the fewest contacts among those within ``tolerance_pct`` points of the
    best success (ties: the first). One rule for the BV's gains and for the learned tables."""
    best = max(r[0] for r in rows)
    ok = [i for i, r in enumerate(rows) if 100.0 * (best - r[0]) / r[2] <= tolerance_pct + 1e-9]
    i = min(ok, key=lambda k: (rows[k][1], k))
    return Choice(i, rows[i][0] / rows[i][2], rows[i][1])


def _stats(results: dict, specs: list[dict]) -> tuple[int, float, int]:
    ms = [results[tr.key_of(s)]["metrics"] for s in specs]
    return sum(m["success"] for m in ms), sum(m["collisions"] for m in ms) / len(ms), len(ms)


@dataclass
class Stage1:
    """The validation jobs: every gain set and every trained table on every validation layout."""

    trainings: dict[str, dict]  #: policy id -> training spec
    gain_specs: dict[tuple[str, int], list[dict]]  #: (gid, gain index) -> validation trials
    table_specs: dict[tuple[str, str, int], list[dict]]  #: (gid, variant, seed) -> validation trials
    pids: dict[tuple[str, str, int], str]  #: (gid, variant, seed) -> policy id


def stage1(s: Study, geos: list[Geometry]) -> Stage1:
    sim = tr.sim_dict(s.scenario)
    seeds = [layouts.eval_layout(s.validation_seed, i) for i in range(s.validation_trials)]
    st = Stage1({}, {}, {}, {})
    for g in geos:
        for gi, gains in enumerate(s.gains.points()):
            st.gain_specs[g.gid, gi] = [tr.trial_spec("classical_bv", sim, x, x, None, g.robot, gains=gains)
                                        for x in seeds]
        for v, seed in itertools.product(s.variants, s.seeds):
            spec = tr.training_spec(v, s.scenario, s.episodes, seed, g.robot)
            pid = policy_id(tr.key_of(spec))
            st.trainings[pid] = spec
            st.pids[g.gid, v, seed] = pid
            st.table_specs[g.gid, v, seed] = [tr.trial_spec("qbv_int8", sim, x, x, pid, g.robot) for x in seeds]
    return st


@dataclass
class Chosen:
    gains: dict[str, Choice]  #: gid -> the BV's chosen gain set
    tables: dict[tuple[str, str], Choice]  #: (gid, variant) -> the chosen seed (index into seeds)
    gain_rows: dict[tuple[str, int], tuple[int, float, int]]
    table_rows: dict[tuple[str, str, int], tuple[int, float, int]]


def pick(s: Study, geos: list[Geometry], st: Stage1, results: dict) -> Chosen:
    gain_rows = {k: _stats(results, v) for k, v in st.gain_specs.items()}
    table_rows = {k: _stats(results, v) for k, v in st.table_specs.items()}
    npts = len(s.gains.points())
    gains = {g.gid: choose([gain_rows[g.gid, i] for i in range(npts)], s.tolerance_pct) for g in geos}
    tables = {(g.gid, v): choose([table_rows[g.gid, v, seed] for seed in s.seeds], s.tolerance_pct)
              for g in geos for v in s.variants}
    return Chosen(gains, tables, gain_rows, table_rows)


#: the test arms besides the learned variants: the re-tuned BV and the BV with its shipped gains
BV_TUNED, BV_SHIPPED = "classical_bv (re-tuned)", "classical_bv (shipped gains)"


def stage2(s: Study, geos: list[Geometry], st: Stage1, ch: Chosen, rec: str) -> dict[tuple[str, str], list[dict]]:
    """(gid, arm) -> the test trials: the re-tuned BV, the shipped-gain BV, each variant's table;
    ``trials`` of them for the recommended geometry ``rec``, ``screen_trials`` for the others if set."""
    sim = tr.sim_dict(s.scenario)
    pts = s.gains.points()
    out: dict[tuple[str, str], list[dict]] = {}
    for g in geos:
        n = s.trials if not s.screen_trials or g.gid == rec else min(s.trials, s.screen_trials)
        seeds = [layouts.eval_layout(s.eval_seed, i) for i in range(n)]
        tuned = pts[ch.gains[g.gid].index]
        out[g.gid, BV_TUNED] = [tr.trial_spec("classical_bv", sim, x, x, None, g.robot, gains=tuned) for x in seeds]
        out[g.gid, BV_SHIPPED] = [tr.trial_spec("classical_bv", sim, x, x, None, g.robot) for x in seeds]
        for v in s.variants:
            pid = st.pids[g.gid, v, s.seeds[ch.tables[g.gid, v].index]]
            out[g.gid, v] = [tr.trial_spec("qbv_int8", sim, x, x, pid, g.robot) for x in seeds]
    return out


def recommend(s: Study, geos: list[Geometry], ch: Chosen) -> tuple[str, str]:
    """``(gid, variant)`` the study recommends, from validation numbers only: the learned table
    with the fewest contacts among those whose validation success is at least 95 % and within
    the tolerance of its geometry's re-tuned BV; failing that, the BV's best geometry (fewest
    contacts at >= 95 %, else the highest success) with the first variant."""
    ok = [(c.contacts, gi, vi) for gi, g in enumerate(geos) for vi, v in enumerate(s.variants)
          for c in [ch.tables[g.gid, v]]
          if c.success >= 0.95 and 100 * (ch.gains[g.gid].success - c.success) <= s.tolerance_pct + 1e-9]
    if ok:
        _, gi, vi = min(ok)
        return geos[gi].gid, s.variants[vi]
    bv = [(ch.gains[g.gid].success < 0.95, ch.gains[g.gid].contacts if ch.gains[g.gid].success >= 0.95
           else -ch.gains[g.gid].success, i) for i, g in enumerate(geos)]
    return geos[min(bv)[2]].gid, s.variants[0]
