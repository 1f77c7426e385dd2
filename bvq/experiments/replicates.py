"""Training seeds as replicates (``[training] replicates = N`` of an experiment plan).

A learned controller's figure is a distribution over training seeds, not one run: each seed's
table on the same trials gives one success rate and one contacts-per-episode figure; the table
reports their interquartile mean with a 95 % stratified-bootstrap CI (rliable's practice) and the
probability that a seed's table beats the classical BV on the same trials.
"""

from __future__ import annotations

from collections import defaultdict

from bvq.experiments.registry import LABELS
from bvq.stats import iqm_ci95, prob_improvement

HEADER = ["scenario", "controller", "seeds", "success_iqm", "success_ci_lo", "success_ci_hi", "success_worst",
          "success_best", "contacts_iqm", "contacts_ci_lo", "contacts_ci_hi", "bv_success", "bv_contacts", "p_improvement_over_bv",
          "per_seed_success"]


def rows(jobs, results: dict, key_of) -> list[list]:
    """One row per (scenario, learned controller) of the plan's ``rep`` jobs; the classical BV's
    success on the same trials comes from the main jobs ("" when the plan does not run it)."""
    per: dict[tuple, dict[int, list[dict]]] = defaultdict(lambda: defaultdict(list))
    bv: dict[str, list[dict]] = defaultdict(list)
    for j in jobs:
        m = results[key_of(j.spec)]["metrics"]
        if j.tag[0] == "rep":
            per[j.tag[1], j.tag[2]][j.tag[3]].append(m)
        elif j.tag[0] == "main" and j.tag[2] == "classical_bv":
            bv[j.tag[1]].append(m)
    out = []
    for (scen, ctrl), seeds in per.items():
        rates = [sum(m["success"] for m in ms) / len(ms) for ms in seeds.values()]
        contacts = [sum(m["collisions"] for m in ms) / len(ms) for ms in seeds.values()]
        s, s_lo, s_hi = iqm_ci95([rates])
        c, c_lo, c_hi = iqm_ci95([contacts])
        b = [sum(m["success"] for m in bv[scen]) / len(bv[scen])] if bv[scen] else []
        bc = sum(m["collisions"] for m in bv[scen]) / len(bv[scen]) if bv[scen] else ""
        p = prob_improvement([rates], [b]) if b else ""
        out.append([scen, ctrl, len(rates), s, s_lo, s_hi, min(rates), max(rates), c, c_lo, c_hi,
                    b[0] if b else "", bc, p, ";".join(f"{r:.4f}" for r in rates)])
    return out


def markdown(table: list[list], seed0: int) -> list[str]:
    """report.md's section (none for a one-seed plan)."""
    if not table:
        return []
    return ["## Training seeds as replicates\n",
            f"Each training seed from {seed0} on, its table on the same trials as every other row; the "
            "interquartile mean over seeds with its 95 % stratified-bootstrap CI; P(> BV): the chance a "
            "seed's table reaches more goals than the classical BV on these trials (ties count half).\n",
            "| scenario | controller | seeds | success IQM [95% CI] | worst / best seed | contacts/ep IQM [95% CI] "
            "| BV success, contacts/ep | P(> BV) |", "|---|---|---|---|---|---|---|---|",
            *(f"| {r[0]} | {LABELS[r[1]]} | {r[2]} | {100 * r[3]:.1f}% [{100 * r[4]:.1f}, {100 * r[5]:.1f}] | "
              f"{100 * r[6]:.0f} / {100 * r[7]:.0f}% | {r[8]:.2f} [{r[9]:.2f}, {r[10]:.2f}] | "
              + (f"{100 * r[11]:.0f}%, {r[12]:.2f} | {r[13]:.2f} |" if r[11] != "" else "– | – |") for r in table), ""]
