"""The unit-spread study's report (``report.md`` and ``results.json``): each arm's success on the
nominal robot and on the units, the loss from the nominal robot, what each remedy wins back, and
the targets of issue 22 items 5 and 6 judged plainly.

A learned arm's figure is over its training seeds: each unit's success per seed, summarised by
the interquartile mean over units x seeds with a 95 % stratified bootstrap CI (units are the
strata, :func:`bvq.stats.iqm_ci95`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import NamedTuple

import numpy as np

from bvq import atomic
from bvq.experiments import trials as tr
from bvq.experiments.spread import NOMINAL, Jobs, Study, seeds_of
from bvq.stats import iqm, iqm_ci95, wilson_ci95

LEARNED = ("nominal", "randomized", "sharps", "calibrated", "trim+floor", "calibrated+trim+floor", "calibrated+trim")


class Target(NamedTuple):
    """One target: the measured value (a share with its CI, or points), its bound and which side."""

    value: float | tuple[float, float, float] | None
    bound: float
    upper: bool  #: the value must be at most the bound (else at least)
    points: bool = False  #: success points, not a share


def _success(results: dict, specs: list[dict]) -> float:
    return float(np.mean([results[tr.key_of(x)]["metrics"]["success"] for x in specs]))


def _contacts(results: dict, specs: list[dict]) -> float:
    return float(np.mean([results[tr.key_of(x)]["metrics"]["collisions"] for x in specs]))


def table(s: Study, j: Jobs, results: dict) -> dict:
    """Per arm: per unit, per seed, the success (and contacts) on the test layouts."""
    out: dict = {}
    for (unit, arm), specs in j.arms.items():
        base = arm.rsplit(" ", 1)[0] if arm.rsplit(" ", 1)[-1].isdigit() else arm
        cell = out.setdefault(base, {}).setdefault(unit, {"success": [], "contacts": []})
        cell["success"].append(_success(results, specs))
        cell["contacts"].append(_contacts(results, specs))
    return out


def summary(s: Study, t: dict) -> dict:
    """Each learned arm's IQM success on the units and its loss and recovery, with 95 % CIs."""
    units = [u for u in t["nominal"] if u != NOMINAL]
    nom = np.array(t["nominal"][NOMINAL]["success"])  # per seed: the nominal gate on the nominal robot
    loss_nom = [nom - np.array(t["nominal"][u]["success"]) for u in units]  # per unit, per seed
    out = {}
    for arm in LEARNED:
        if arm not in t:
            continue
        succ = [t[arm][u]["success"] for u in units]
        loss = [nom - np.array(x) for x in succ]
        rec = [np.array(ln) - np.array(lx) for ln, lx in zip(loss_nom, loss)]
        own = np.array(t[arm][NOMINAL]["success"]) if NOMINAL in t[arm] else nom  # the arm on the nominal robot
        own_loss = [own - np.array(x) for x in succ]
        out[arm] = {"success": iqm_ci95(succ), "loss": iqm_ci95(loss), "recovered": iqm_ci95(rec),
                    "own_loss": iqm_ci95(own_loss), "share": share_ci95(rec, loss_nom),
                    "own_loss_share": share_ci95(own_loss, loss_nom),
                    "nominal_robot": float(np.mean(own)) if NOMINAL in t[arm] else None}
    bv = t["BV"]
    out["BV"] = {"nominal_robot": bv[NOMINAL]["success"][0],
                 "success": float(np.mean([bv[u]["success"][0] for u in units]))}
    if "BV sharps" in t:
        cal = t["BV sharps"]
        out["BV sharps"] = {"success": float(np.mean([cal[u]["success"][0] for u in units])),
                            "nominal_robot": cal[NOMINAL]["success"][0] if NOMINAL in cal else None}
    out["targets"] = targets(out)
    return out


def share_ci95(part, whole, reps: int = 2000, seed: int = 0) -> tuple[float, float, float] | None:
    """IQM(part) / IQM(whole) over units x seeds, with a 95 % CI from a paired stratified bootstrap
    (each draw resamples the seeds within every unit, the same ones for both); None without a loss."""
    part = [np.asarray(x, dtype=float) for x in part]
    whole = [np.asarray(x, dtype=float) for x in whole]
    den = iqm(np.concatenate(whole))
    if den <= 0:
        return None
    rng = np.random.default_rng(seed)
    draws = []
    for _ in range(reps):
        idx = [rng.integers(0, len(w), len(w)) for w in whole]
        d = iqm(np.concatenate([w[i] for w, i in zip(whole, idx)]))
        if d > 0:
            draws.append(iqm(np.concatenate([p[i] for p, i in zip(part, idx)])) / d)
    lo, hi = np.percentile(draws, [2.5, 97.5])
    return iqm(np.concatenate(part)) / den, float(lo), float(hi)


def targets(summ: dict) -> dict:
    """Issue 22 item 5's targets, each measured figure beside its bound: the randomized gate loses
    at most half what the nominal one loses and costs the nominal robot at most a point; the Sharp
    calibration wins back at least 90 % of the loss."""
    out = {}
    nom, ran = summ["nominal"], summ.get("randomized")
    if ran is not None:  # each gate's loss from its own success on the nominal robot
        out["randomized loss / nominal loss"] = Target(ran["own_loss_share"], 0.5, upper=True)
        out["randomized cost on the nominal robot (points)"] = Target(
            100 * (nom["nominal_robot"] - ran["nominal_robot"]), 1.0, upper=True, points=True)
    if "sharps" in summ:
        out["sharps recovered / nominal loss"] = Target(summ["sharps"]["share"], 0.9, upper=False)
    return out


def odometry(t: dict) -> list[tuple[str, float, float]]:
    """The odometry units: (unit, the BV before, after calibration)."""
    return [(u[4:], t["BV"][u]["success"][0], t["BV calibrated"][u]["success"][0])
            for u in t.get("BV calibrated", {})]


def _pct(ci) -> str:
    m, lo, hi = ci
    return f"{100 * m:.1f} [{100 * lo:.1f}, {100 * hi:.1f}]"


def _target(name: str, t: Target) -> str:
    if t.value is None:
        return f"* {name}: no loss to measure against"
    val, ci = t.value, ""
    if isinstance(val, tuple):  # a share with its CI
        val, lo, hi = val
        ci = f" [{100 * lo:.0f}, {100 * hi:.0f}]"
    met = val <= t.bound if t.upper else val >= t.bound
    shown, limit = (f"{val:.1f}", f"{t.bound:.1f}") if t.points else (f"{100 * val:.0f} %", f"{100 * t.bound:.0f} %")
    return f"* {name}: {shown}{ci} ({'at most' if t.upper else 'at least'} {limit}): {'met' if met else 'missed'}"


def markdown(s: Study, t: dict, summ: dict, command: str) -> str:
    units = [u for u in t["BV"] if u != NOMINAL and not u.startswith("odo ")]
    intro = (f"{len(units)} units of the testing range (E), {s.trials} unseen layouts each (eval seed 21), "
             + (f"{s.seeds} outer seeds of `bvq train` (each gate its export from up to {s.fit_seeds} training seeds)"
                if s.fit_seeds else f"{s.seeds} training seeds")
             + "; learned figures are IQMs over units x seeds with 95 % stratified bootstrap CIs (success in %).")
    lines = [f"# Unit spread: `{command}`", "", intro, "",
             "| arm | nominal robot | units | loss from the nominal gate's nominal | its own loss (from its nominal) "
             "| recovered of the nominal gate's loss |",
             "|---|---|---|---|---|---|"]
    for arm in LEARNED:
        if arm in summ:
            a = summ[arm]
            nr = "" if a["nominal_robot"] is None else f"{100 * a['nominal_robot']:.1f}"
            own = _pct(a["own_loss"]) if a["nominal_robot"] is not None else ""
            lines.append(f"| {arm} | {nr} | {_pct(a['success'])} | {_pct(a['loss'])} | {own} | {_pct(a['recovered'])} |")
    b = summ["BV"]
    lines.append(f"| classical BV (tuned gains) | {100 * b['nominal_robot']:.1f} | {100 * b['success']:.1f} | | | |")
    if "BV sharps" in summ:
        c = summ["BV sharps"]
        nr = "" if c.get("nominal_robot") is None else f"{100 * c['nominal_robot']:.1f}"
        lines.append(f"| classical BV, Sharps calibrated | {nr} | {100 * c['success']:.1f} | | | |")
    lines += ["", "Targets (issue 22 item 5):", ""] + [_target(k, v) for k, v in summ["targets"].items()]
    cols = [a for a in ("BV", "BV sharps", *LEARNED) if a in t]
    lines += ["", "Per unit (mean over seeds):", "", "| unit | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
    for u in [NOMINAL, *units]:
        cells = [f"{100 * np.mean(t[a][u]['success']):.1f}" if u in t[a] else "" for a in cols]
        lines.append(f"| {u} | " + " | ".join(cells) + " |")
    odo = odometry(t)
    if odo:
        lines += ["", "Odometry calibration (wheel and track errors only, the classical BV):", "",
                  "| unit | before | after `bvq calibrate --odometry` |", "|---|---|---|"]
        lines += [f"| {u} | {100 * a:.1f} | {100 * c:.1f} |" for u, a, c in odo]
        worst = min(c for _, _, c in odo)
        lines.append(f"\nThe nominal robot: {100 * t['BV'][NOMINAL]['success'][0]:.1f} %; the worst calibrated unit "
                     f"{100 * worst:.1f} % (target: within 2 points).")
    return "\n".join(lines) + "\n"


def write(s: Study, j: Jobs, results: dict, out: Path, command: str) -> None:
    t = table(s, j, results)
    summ = summary(s, t)
    data = {"study": "spread", "command": command, "gains": j.gains, "table": t, "summary": summ,
            "seeds": seeds_of(s), "wilson_nominal_bv": wilson_ci95(round(t["BV"][NOMINAL]["success"][0] * s.trials),
                                                                    s.trials)}
    atomic.write_all({out / "results.json": json.dumps(data, indent=1, default=float) + "\n",
                      out / "report.md": markdown(s, t, summ, command)})
