"""The envelope study's outputs: ``summary.csv``, ``seeds.csv``, ``fig_envelope.png``,
``report.md`` and every exported policy (``policies/<robot>.json``), written together."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

from bvq import atomic
from bvq.experiments.envelope import Study
from bvq.experiments.figures import new_figure, png_bytes
from bvq.experiments.fit import Fit
from bvq.experiments.report import csv_text
from bvq.pipeline import policy as pf
from bvq.robot import RobotProfile
from bvq.stats import iqm_ci95, prob_improvement

SUMMARY_HEADER = ["robot", "base", "k_inh", "k_goal", "range_mm", "exported", "controller", "success", "success_lo",
                  "success_hi", "contacts", "contacts_lo", "contacts_hi", "stopped_out", "meets_target"]


def _meets(s: Study, row: dict) -> bool:
    return row["success"] >= s.target_success and row["contacts"] <= s.target_contacts


def summary(s: Study, fits: list[tuple[RobotProfile, Fit]]) -> list[list]:
    """One row per robot and controller on the test block."""
    rows = []
    for p, f in fits:
        g = asdict(f.gains)
        kind = "learned gate" if f.learned else "tuned BV"
        for r in f.test:
            d = r.summary()
            rows.append([p.name, *g.values(), kind, r.name, d["success"], *d["success_ci"], d["contacts"],
                         *d["contacts_ci"], d["stopped_out"], _meets(s, d)])
    return rows


def replicates(fits: list[tuple[RobotProfile, Fit]]) -> list[list]:
    """Per robot: the trained tables' test success as replicates (IQM, 95 % CI) and P(gate > tuned BV)."""
    rows = []
    for p, f in fits:
        runs = [r.rate for r in f.seeds]
        iqm, lo, hi = iqm_ci95([runs])
        bv = next(r for r in f.test if r.name == "tuned BV").rate
        rows.append([p.name, len(runs), iqm, lo, hi, prob_improvement([runs], [[bv]]), min(runs), max(runs)])
    return rows


def figure(s: Study, fits: list[tuple[RobotProfile, Fit]], command: str) -> bytes:
    """Success and contacts per robot: the exported controller, the tuned BV, the shipped BV."""
    plt, fig, (ax1, ax2) = new_figure(2, w=6.5, h=0.34 * len(fits) + 1.6, sharey=True)
    names = [p.name for p, _ in fits]
    for k, (arm, mark) in enumerate((("exported", "o"), ("tuned BV", "s"), ("shipped BV", "x"))):
        ys = [i + 0.2 * (k - 1) for i in range(len(fits))]
        rows = [next(r for r in f.test if r.name == arm).summary() for _, f in fits]
        for ax, key, scale in ((ax1, "success", 100), (ax2, "contacts", 1)):
            ax.errorbar([scale * r[key] for r in rows], ys, marker=mark, ls="none", label=arm,
                        xerr=[[scale * max(0.0, r[key] - r[f"{key}_ci"][0]) for r in rows],
                              [scale * max(0.0, r[f"{key}_ci"][1] - r[key]) for r in rows]])
    ax1.axvline(100 * s.target_success, color="grey", ls=":")
    ax2.axvline(s.target_contacts, color="grey", ls=":")
    ax1.set_yticks(range(len(fits)), names)
    ax1.invert_yaxis()
    ax1.set_xlabel(f"goals reached, % of {s.trials} unseen layouts (95 % CI)")
    ax2.set_xlabel("contacts per episode (95 % CI)")
    ax1.legend(loc="lower left", fontsize=8)
    fig.suptitle(command, fontsize=8)
    return png_bytes(plt, fig, rect=(0, 0, 1, 0.97))


def _cell(d: dict) -> str:
    lo, hi = d["success_ci"]
    return f"{100 * d['success']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}], {d['contacts']:.2f}, {100 * d['stopped_out']:.1f} %"


def _randomized(s: Study) -> list[str]:
    """The line that says the gates trained over drawn units, when they did."""
    if not s.randomize:
        return []
    return [f"Each gate trained over {s.randomize} drawn units of its robot varying "
            f"{', '.join(s.randomize_parts)} (`bvq train --randomize {s.randomize}`).\n"]


def markdown(s: Study, fits, summary_rows, rep_rows, command: str) -> str:
    met = sum(1 for r in summary_rows if r[6] == "exported" and r[-1])
    out = [f"# The envelope study\n\n`{command}`: {len(fits)} robots; test: {s.trials} unseen layouts each "
           f"(eval seed 21), the board's odometry. Target: the exported controller reaches "
           f">= {100 * s.target_success:g} % with <= {s.target_contacts:g} contacts per episode: met on "
           f"{met} of {len(fits)}.\n",
           *_randomized(s),
           "Each cell: goals [95 % CI], contacts per episode, stops outside the goal zone.\n",
           "| robot | tuned gains (base, inh, goal, range) | exported | exported | tuned BV | shipped BV |",
           "|---|---|---|---|---|---|"]
    for p, f in fits:
        g = f.gains
        cells = {r.name: _cell(r.summary()) for r in f.test}
        out.append(f"| {p.name} | {g.base:g}, {g.k_inh:g}, {g.k_goal:g}, {g.range_mm} | "
                   f"{'learned gate' if f.learned else 'tuned BV'} | {cells['exported']} | "
                   f"{cells['tuned BV']} | {cells['shipped BV']} |")
    out += ["", f"The learned gate over each robot's tuned BV, {s.seeds} training seeds as replicates "
            "(test success: interquartile mean, 95 % stratified bootstrap CI; P(gate > tuned BV)):", "",
            "| robot | seeds | IQM | 95 % CI | P(improvement) | worst | best |", "|---|---|---|---|---|---|---|"]
    out += [f"| {r[0]} | {r[1]} | {100 * r[2]:.1f} % | [{100 * r[3]:.1f}, {100 * r[4]:.1f}] | {r[5]:.2f} | "
            f"{100 * r[6]:.1f} % | {100 * r[7]:.1f} % |" for r in rep_rows]
    out.append("\n![success and contacts per robot](fig_envelope.png)\n")
    return "\n".join(out)


def write(s: Study, fits: list[tuple[RobotProfile, Fit]], out: Path, command: str) -> None:
    rows, reps = summary(s, fits), replicates(fits)
    files: dict[Path, str | bytes] = {
        out / "summary.csv": csv_text(rows, SUMMARY_HEADER),
        out / "seeds.csv": csv_text(reps, ["robot", "seeds", "iqm", "iqm_lo", "iqm_hi", "p_improvement_over_tuned_bv",
                                           "worst", "best"]),
        out / "fig_envelope.png": figure(s, fits, command),
        out / "report.md": markdown(s, fits, rows, reps, command),
    }
    for p, f in fits:
        files[out / "policies" / f"{p.name}.json"] = pf.dumps(f.policy)
    atomic.write_all(files)
