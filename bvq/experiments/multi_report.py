"""The multi-robot study's outputs: ``summary.csv``, ``seeds.csv``, ``training_log.csv`` and
``report.md`` (with the plain verdict: does learning pay), written together.

Per scenario and controller, every figure is per robot-episode. The classical BVs: the mean over
the trials with a t-based 95 % CI over the trials. A learned arm: each training seed's mean over
the same trials is one replicate; their interquartile mean with a stratified bootstrap 95 % CI
(bvq/stats.py). A learned arm *pays* on a scenario when its success CI lies above the BVs'
mean without more contacts (its contact CIs not above the BVs' means); it *loses* when its
success CI lies below; otherwise the difference is not resolved by these seeds.
"""

from __future__ import annotations

from pathlib import Path

from bvq import atomic
from bvq.experiments import arena_trials as at
from bvq.experiments.multi import Jobs, Study
from bvq.experiments.report import csv_text
from bvq.experiments.trials import key_of
from bvq.stats import iqm_ci95, mean_ci95

METRICS = ("success", "robot_contacts", "wall_contacts")
HEADER = ["scenario", "controller", "replicates", *(f"{m}{s}" for m in METRICS for s in ("", "_lo", "_hi"))]


def _per_trial(results: dict, trials: list[dict], metric: str) -> list[float]:
    """Each trial's mean over its robots."""
    out = []
    for t in trials:
        vals = results[key_of(t)]["metrics"][metric]
        out.append(sum(float(v) for v in vals) / len(vals))
    return out


def summary(s: Study, j: Jobs, results: dict) -> list[list]:
    rows = []
    for scenario in s.scenarios:
        base = j.trials[(scenario, at.BASELINE, 0)]
        cells = [mean_ci95(_per_trial(results, base, m)) for m in METRICS]
        rows.append([scenario, f"{s.robots} classical BVs", len(base), *(v for c in cells for v in c)])
        for arm in s.arms:
            reps = {m: [sum(v) / len(v) for v in (_per_trial(results, j.trials[(scenario, arm, k)], m)
                                                   for k in range(s.seeds))] for m in METRICS}
            rows.append([scenario, arm, s.seeds, *(v for m in METRICS for v in iqm_ci95([reps[m]]))])
    return rows


def seeds(s: Study, j: Jobs, results: dict) -> list[list]:
    return [[scenario, arm, k, *(sum(v) / len(v) for v in (_per_trial(results, j.trials[(scenario, arm, k)], m)
                                                          for m in METRICS))]
            for scenario in s.scenarios for arm in s.arms for k in range(s.seeds)]


def verdict(bv: list, arm: list) -> str:
    """"pays", "loses" or "not resolved" (the rule in the module docstring); rows as :data:`HEADER`."""
    success_lo, success_hi = arm[4], arm[5]
    more_contacts = arm[7] > bv[6] or arm[10] > bv[9]
    if success_lo > bv[3] and not more_contacts:
        return "pays"
    if success_hi < bv[3]:
        return "loses"
    return "not resolved"


def _fmt(row: list, i: int, pct: bool) -> str:
    k = 100 if pct else 1
    return f"{k * row[i]:.{1 if pct else 2}f}{' %' if pct else ''} [{k * row[i + 1]:.{1 if pct else 2}f}, " \
           f"{k * row[i + 2]:.{1 if pct else 2}f}]"


def markdown(s: Study, rows: list[list], command: str) -> str:
    out = [f"# The multi-robot study\n\n`{command}`: {s.robots} robots learn together in `{s.train_scenario}` "
           f"({s.episodes} episodes, a new training layout each, {s.seeds} training seeds per arm); then "
           f"{s.trials} unseen layouts (eval seed {s.eval_seed}) of each scenario, the learned int8 tables "
           f"against {s.robots} classical BVs. Per robot-episode, 95 % CIs (BVs: over the trials; learned: "
           "IQM over the seeds, stratified bootstrap).\n",
           "| scenario | controller | success | robot-robot contacts | other contacts | learning |",
           "|---|---|---|---|---|---|"]
    verdicts = []
    for scenario in s.scenarios:
        mine = [r for r in rows if r[0] == scenario]
        bv = mine[0]
        for r in mine:
            v = "" if r is bv else verdict(bv, r)
            if v:
                verdicts.append((scenario, r[1], v))
            out.append(f"| {scenario} | {r[1]} | {_fmt(r, 3, True)} | {_fmt(r, 6, False)} | {_fmt(r, 9, False)} | {v} |")
    pays = [f"{a} in {sc}" for sc, a, v in verdicts if v == "pays"]
    loses = [f"{a} in {sc}" for sc, a, v in verdicts if v == "loses"]
    out.append("\n**Does learning pay?** " + (f"Yes for {', '.join(pays)}. " if pays else "Not anywhere here. ")
               + (f"It loses to the classical BVs for {', '.join(loses)}. " if loses else "")
               + f"{len(verdicts) - len(pays) - len(loses)} of {len(verdicts)} comparisons are not resolved by "
               f"{s.seeds} seeds.\n")
    return "\n".join(out)


def write(s: Study, j: Jobs, results: dict, trained: dict, out: Path, command: str) -> None:
    rows = summary(s, j, results)
    logs = "".join(f"# {arm} seed {k}\n{trained[pid]['log']}" for arm, pids in j.pids.items()
                   for k, pid in enumerate(pids))
    atomic.write_all({
        out / "summary.csv": csv_text(rows, HEADER),
        out / "seeds.csv": csv_text(seeds(s, j, results), ["scenario", "arm", "seed", *METRICS]),
        out / "training_log.csv": logs,
        out / "report.md": markdown(s, rows, command),
    })
