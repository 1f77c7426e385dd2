"""``bvq energy``'s numbers: energy per episode by controller and scenario, and two policies
compared on the same unseen layouts.

Episodes, per-cell summaries and Welch tests are :mod:`bvq.experiments.evaluate`'s, so a cell
here and ``bvq evaluate`` on the same policy, scenario and seed agree to the last digit.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

from bvq.controllers.episode import EpisodeResult
from bvq.errors import BvqError
from bvq.experiments.evaluate import Summary, run_trials, summarize, welch_fields
from bvq.experiments.registry import LABELS, NEEDS_POLICY, controller_in_world
from bvq.pipeline import policy as pf
from bvq.robot import DEFAULT as DEFAULT_ROBOT
from bvq.robot import trained_for
from bvq.sim.config import load_config
from bvq.stats import Welch

#: the EpisodeResult fields :func:`compare_policies` tests, in the order it reports them, and their labels
COMPARED = {"collisions": "collisions/episode", "success": "success", "path_length_m": "path length m",
            "energy_j": "energy J", "mean_power_w": "mean power W", "peak_power_w": "peak power W",
            "peak_current_a": "peak current A", "motor_energy_j": "motor energy J",
            "high_load_s": "high-load time s", "time_s": "episode time s"}


def run_cell(controller: str, scenario: str, policy_path: str | None, trials: int,
             eval_seed: int) -> tuple[list[EpisodeResult], int]:
    """One controller over ``trials`` unseen layouts of a scenario, and its memory in bytes.
    Plain arguments, so a process pool can ship it."""
    cfg = load_config(scenario)
    policy = pf.load(policy_path) if controller in NEEDS_POLICY else None
    ctrl, world = controller_in_world(controller, policy, cfg, trained_for(policy) if policy else DEFAULT_ROBOT)
    return run_trials(world, [ctrl], eval_seed, trials)[ctrl.name], ctrl.memory_bytes()


def require_ticks(policy_paths: list[str], scenarios: list[str]) -> None:
    """Before any episode: each policy must have been trained at the tick each scenario runs at
    (as ``bvq evaluate`` requires), or its numbers would be a different controller's."""
    for path in policy_paths:
        policy = pf.load(path)
        for s in scenarios:
            policy.require_tick(load_config(s).dt_s, f"scenario {s}", f"{path} cannot be measured in it")


def run_cells(cells: list[tuple[str, str, str | None]], trials: int, eval_seed: int,
              jobs: int) -> list[tuple[list[EpisodeResult], int]]:
    """:func:`run_cell` of each ``(controller, scenario, policy_path)``, one process per cell when
    ``jobs`` > 1 (every episode is seeded, so the results do not depend on ``jobs``)."""
    args = [(c, s, p, trials, eval_seed) for c, s, p in cells]
    if jobs <= 1:
        return [run_cell(*a) for a in args]
    with ProcessPoolExecutor(jobs) as ex:
        return list(ex.map(run_cell, *zip(*args)))


def _label(controller: str, policy_path: str | None) -> str:
    if controller in NEEDS_POLICY and policy_path:
        return f"{LABELS[controller]}, {pf.load(policy_path).variant} variant"
    return LABELS[controller]


def report_cells(controllers: list[str], scenarios: list[str], policies: list[str], trials: int,
                 eval_seed: int, jobs: int) -> tuple[list[str], list[dict]]:
    """Every controller (a Q-BV once per policy) in every scenario: ``(row labels, cells)``, a cell
    being the JSON-ready dict ``bvq energy report`` prints and writes."""
    for c in controllers:
        if c not in LABELS:
            raise BvqError(f"unknown controller {c!r} (choose from {', '.join(LABELS)})")
    for names, what in ((controllers, "controller"), (scenarios, "scenario")):
        dup = next((x for i, x in enumerate(names) if x in names[:i]), None)
        if dup is not None:
            raise BvqError(f"{what} {dup!r} is listed twice")
    if any(c in NEEDS_POLICY for c in controllers):
        require_ticks(policies, scenarios)
    rows_of = [(c, p) for c in controllers for p in (policies if c in NEEDS_POLICY else [None])]
    labels = [_label(c, p) for c, p in rows_of]
    dup = next((x for i, x in enumerate(labels) if x in labels[:i]), None)
    if dup is not None:
        raise BvqError(f"two policies give the row {dup!r}: the report could not tell them apart")
    cells = [(lab, c, s, p) for lab, (c, p) in zip(labels, rows_of) for s in scenarios]
    runs = run_cells([(c, s, p) for _, c, s, p in cells], trials, eval_seed, jobs)
    return labels, [_cell(lab, sc, summarize(lab, res, mem)) for (lab, _, sc, _), (res, mem) in zip(cells, runs)]


def _cell(lab: str, scenario: str, s: Summary) -> dict:
    return {"controller": lab, "scenario": scenario, "energy_j": list(s.energy_j), "j_per_m": s.j_per_m,
            "mean_power_w": s.mean_power_w, "peak_power_w": s.peak_power_w, "peak_current_a": s.peak_current_a,
            "motor_energy_j": s.motor_energy_j, "high_load_s": s.high_load_s,
            "battery_life_h": s.battery_life_h, "success_rate": s.success_rate, "collisions": s.collisions[0]}


@dataclass(frozen=True)
class Paired:
    """One scenario of :func:`compare_policies`: the Welch test of each :data:`COMPARED` field, A against B,
    and each side's energy per metre pooled over its trials."""

    tests: dict[str, Welch]
    j_per_m: tuple[float, float]


def compare_policies(pol_a: str, pol_b: str, scenarios: list[str], trials: int, eval_seed: int,
                     quantized: bool, jobs: int) -> dict[str, Paired]:
    """Two policies' Q-BVs on the same unseen layouts of each scenario."""
    require_ticks([pol_a, pol_b], scenarios)
    ctrl = "qbv_int8" if quantized else "qbv_float"
    runs = run_cells([(ctrl, s, p) for p in (pol_a, pol_b) for s in scenarios], trials, eval_seed, jobs)
    out = {}
    for sc, (a, mem_a), (b, mem_b) in zip(scenarios, runs, runs[len(scenarios):]):
        out[sc] = Paired(welch_fields(a, b, COMPARED),
                         (summarize("A", a, mem_a).j_per_m, summarize("B", b, mem_b).j_per_m))
    return out
