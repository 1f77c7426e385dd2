"""``report.md`` of the paper experiment: one section per table, from the rows :mod:`report` built."""

from __future__ import annotations

import math

import numpy as np

from bvq.experiments.registry import LABELS
from bvq.experiments.report import METRIC_LABEL, mean_ci
from bvq.stats import format_p, wilson_ci95

FIGURES = (("fig1_training.png", "Fig. 1: training (Q-table stability, reward)"),
           ("fig2_dynamic.png", "Fig. 2: trajectories among moving obstacles"),
           ("fig3_noise.png", "Fig. 3: success versus sensor noise"),
           ("fig4_corridor.png", "Fig. 4: corridor trajectories, Q-BV against potential fields"))


def _pct(x: float) -> str:
    return "n/a" if x != x else f"{100 * x:.0f}%"


def _num(x: float, d: int = 2) -> str:
    return "n/a" if x != x else f"{x:.{d}f}"


def markdown(plan, groups, t1, t2, t2_timing, claims, fails, sweep_rows, gen_rows, knows, elapsed_s, counts,
             energy, replicates_md: list[str]) -> str:
    """The whole report; a table with no rows (Table 1 without a log, no sweep) is left out."""
    lines = [*_head(plan, knows, elapsed_s, counts), *(_table1(t1) if t1 else []), *_table2(t2, t2_timing),
             *_scenarios(groups), *replicates_md, *_claims(claims), *_energy(energy), *_failures(fails),
             *(_sweep(sweep_rows) if sweep_rows else []), *(_generalization(gen_rows) if gen_rows else []),
             "## Figures\n", *(f"![{cap}]({f})\n" for f, cap in FIGURES)]
    return "\n".join(lines) + "\n"


def _head(plan, knows, elapsed_s, counts) -> list[str]:
    return ["# bvq experiment report\n",
            f"Plan: {plan.trials} trials per (controller, scenario); trial i uses layout and world seed "
            f"`eval_layout({plan.eval_seed}, i)` for every controller. Q-BV: variant `{plan.training.variant}`, "
            f"{plan.training.episodes} training episodes, seed {plan.training.seed}"
            + (f" (policy file {plan.training.policy})" if plan.training.policy else "") + ".",
            f"Work: {counts['ran']} jobs run, {counts['cached']} taken from the cache; wall time {elapsed_s:.0f} s.\n",
            "Host timing (µs per decision, % of the 20 ms tick) is the only non-deterministic number here; "
            "every CSV except `timing.csv` and `table2_timing.csv` is byte-reproducible.\n",
            "## What each controller knows\n", "| controller | information used |\n|---|---|",
            *(f"| {LABELS[c]} | {k} |" for c, k in knows.items()), ""]


def _table1(t1) -> list[str]:
    return ["## Table 1: training progress\n",
            "| episodes | collisions/ep (paper) | path m (paper) | Q stability % (paper) | success | mean reward |",
            "|---|---|---|---|---|---|",
            *(f"| {r[0]} | {r[2]:.2f} ({r[7]}) | {r[3]:.2f} ({r[8]}) | {r[4]:.0f} ({r[9]}) | {_pct(r[5])} | {r[6]:.1f} |"
              for r in t1), ""]


def _table2(t2, t2_timing) -> list[str]:
    tim = {r[0]: r for r in t2_timing}
    return ["## Table 2: algorithm comparison (static maze)\n",
            "| controller | success (paper) | memory bytes (paper 'KB') | µs/decision [% of tick] (paper CPU %) "
            "| collisions/ep [95% CI] (paper) |",
            "|---|---|---|---|---|",
            *(f"| {LABELS[r[0]]} | {_pct(r[1])} ({r[6] or '–'}) | {r[2]} ({r[7] or '–'}) | {tr_[1]:.1f} [{tr_[3]:.2f}%] "
              f"({r[8] or '–'}) | {r[3]:.2f} [{r[4]:.2f}, {r[5]:.2f}] ({r[9] if r[9] != '' else '–'}) |"
              for r in t2 for tr_ in [tim[r[0]]]), ""]


def _scenarios(groups) -> list[str]:
    out = ["## All scenarios\n",
           "| scenario | controller | success [95% CI] | collisions/ep [95% CI] | path m | time s (successful) | "
           "curvature var mean (median) | contacts | low-speed share | memory B |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for tag, g in groups.items():
        if tag[0] != "main":
            continue
        s_lo, s_hi = wilson_ci95(g.successes, g.n)
        col = mean_ci(g.values("collisions"))
        imp = g.impacts()
        low = sum(1 for v in imp if v < 0.10) / len(imp) if imp else math.nan
        out.append(f"| {tag[1]} | {LABELS[tag[2]]} | {_pct(g.successes / g.n)} [{_pct(s_lo)}, {_pct(s_hi)}] | "
                   f"{col[0]:.2f} [{col[1]:.2f}, {col[2]:.2f}] | {_num(mean_ci(g.values('path_length_m'))[0])} | "
                   f"{_num(mean_ci(g.values('time_s', True))[0], 1)} | {_num(mean_ci(g.values('curvature_var'))[0])} "
                   f"({_num(float(np.median(g.values('curvature_var'))))}) | "
                   f"{len(imp)} | {_pct(low)} | {max(int(m['memory_bytes']) for m in g.metrics)} |")
    return [*out, ""]


def _claims(claims) -> list[str]:
    return ["## The paper's claims, tested (two-tailed Welch t-tests)\n",
            "| scenario | metric | A vs B | mean A | mean B | t (df) | p | diff [95% CI] | Hedges g | paper |",
            "|---|---|---|---|---|---|---|---|---|---|",
            *(f"| {r[0]} | {METRIC_LABEL.get(r[1], r[1])} | {LABELS[r[2]]} vs {LABELS[r[3]]} | {r[4]:.3g} | "
              f"{r[5]:.3g} | {r[6]:.2f} ({r[7]:.1f}) | {format_p(r[8])} | {r[4] - r[5]:+.3g} [{r[9]:+.3g}, "
              f"{r[10]:+.3g}] | {r[11]:.2f} | {r[12]} |" for r in claims), ""]


def _energy(energy) -> list[str]:
    return ["## Energy (docs/energy.md; the paper: ~6 h on 2000 mAh)\n",
            "| scenario | controller | energy J/ep [95% CI] | mean power W | peak power W | peak motor A | battery h |",
            "|---|---|---|---|---|---|---|",
            *(f"| {r[0]} | {LABELS[r[1]]} | {r[3]:.1f} [{r[4]:.1f}, {r[5]:.1f}] | {r[6]:.3f} | {r[7]:.2f} | "
              f"{r[8]:.3f} | {r[9]:.1f} |" for r in energy), ""]


def _failures(fails) -> list[str]:
    return ["## Failures and contact speed (paper 4.4)\n",
            "| scenario | controller | failures | with contact | only contacts < 10 cm/s | share |",
            "|---|---|---|---|---|---|",
            *(f"| {r[0]} | {LABELS[r[1]]} | {r[2]} | {r[3]} | {r[4]} | {_pct(r[5])} |" for r in fails), ""]


def _sweep(rows) -> list[str]:
    return ["## Success versus sensor noise (Fig. 3)\n",
            "| noise σ % | controller | success [95% CI] | collisions/ep |", "|---|---|---|---|",
            *(f"| {r[0]:g} | {LABELS[r[1]]} | {_pct(r[3])} [{_pct(r[4])}, {_pct(r[5])}] | {r[6]:.2f} |" for r in rows),
            ""]


def _generalization(rows) -> list[str]:
    return ["## Generalization: trained on one layout, tested on unseen ones\n",
            "| layouts | controller | trials | success [95% CI] | collisions/ep [95% CI] |", "|---|---|---|---|---|",
            *(f"| {r[0]} | {LABELS[r[1]]} | {r[2]} | {_pct(r[3])} [{_pct(r[4])}, {_pct(r[5])}] | "
              f"{r[6]:.2f} [{r[7]:.2f}, {r[8]:.2f}] |" for r in rows), ""]
