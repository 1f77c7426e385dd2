"""Tables, statistics and ``report.md`` from finished trials.

Everything in the CSVs except ``timing.csv`` and ``table2_timing.csv`` is a pure function of
the trial results, so two runs of the same plan write byte-identical files. Host timing (µs
per decision) lives only in those two files and in ``report.md``'s marked timing column.
"""

from __future__ import annotations

import csv
import io
import math
import warnings
from collections import defaultdict
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from bvq.learn import trainlog
from bvq.pipeline.targets import TICK_US
from bvq.sim.power import DEFAULT_MODEL
from bvq.stats import mean_ci95, welch, wilson_ci95

#: the paper's Table 2 (success %, "memory usage (KB)", "CPU utilization (%)", collisions/episode)
PAPER_TABLE2 = {
    "qbv_int8": (92, 820, 14, 0.7),
    "astar": (94, 1050, 19, 0.2),
    "potential_fields": (86, 760, 11, 1.1),
    "dwa": (88, 1050, 23, 0.9),
}

#: the paper's Table 1: (first, last episode, collision rate, path length m, Q stability %)
PAPER_TABLE1 = (
    (0, 500, 1.8, 12.4, 5), (501, 1000, 1.6, 11.8, 12), (1001, 1500, 1.4, 10.9, 32),
    (1501, 2000, 1.3, 10.3, 51), (2001, 3000, 1.2, 10.1, 68), (3001, 4000, 0.9, 9.3, 85),
    (4001, 5000, 0.7, 8.9, 95),
)

#: the paper's pairwise claims: (scenario, metric, a, b, paper's statement)
CLAIMS = (
    ("static", "collisions", "qbv_int8", "classical_bv", "1.1 -> 0.3 per episode, t(38) = 6.47, p = 0.005"),
    ("dynamic", "collisions", "qbv_int8", "classical_bv", "1.4 -> 0.6 per episode, t(38) = 5.13, p = 0.011"),
    ("noisy", "collisions", "qbv_int8", "classical_bv", "0.9 -> 0.5 per episode, t(38) = 4.02, p = 0.019"),
    ("static", "success", "qbv_int8", "classical_bv", "92% vs 64%"),
    ("dynamic", "success", "qbv_int8", "classical_bv", "81% vs 43%"),
    ("noisy", "success", "qbv_int8", "classical_bv", "78%, 12 points above the classical BV"),
    ("static", "path_length_m", "qbv_int8", "classical_bv", "28% shorter (Table 1's 12.4 -> 8.9 m)"),
    ("static", "path_length_m", "qbv_int8", "wall_follow", "15-20% shorter than wall following"),
    ("static", "collisions", "qbv_int8", "astar", "0.7 vs 0.6, t(38) = 0.72, p = 0.476 (no difference)"),
    ("static", "collisions", "qbv_int8", "potential_fields", "0.7 vs 1.1, t(38) = 3.95, p = 0.021"),
    ("corridor", "curvature_var", "qbv_int8", "potential_fields", "0.8 vs 2.1 rad/m^2"),
    ("dynamic", "collisions", "qbv_int8", "dwa", "0.7 vs 0.6, t(38) = 0.63, p = 0.532 (no difference)"),
    ("static", "collisions", "qbv_int8", "qbv_float", "(ours) int8 quantization against the float table"),
    ("dynamic", "collisions", "qbv_int8", "qbv_float", "(ours) int8 quantization against the float table"),
)

METRIC_LABEL = {"collisions": "collisions/episode", "success": "success (0/1)", "path_length_m": "path length (m)",
                "curvature_var": "curvature variance (rad/m)^2", "time_s": "completion time (s)"}


def csv_text(rows: Sequence[Sequence], header: Sequence[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([_fmt(v) for v in r])
    return buf.getvalue()


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        if math.isnan(v):
            return ""
        return f"{v:.6g}"
    return str(v)


@dataclass
class Group:
    """Every trial of one (scenario or condition, controller)."""

    metrics: list[dict]
    timing: list[float]

    def values(self, metric: str, successful_only: bool = False) -> list[float]:
        ms = [m for m in self.metrics if m["success"]] if successful_only else self.metrics
        return [float(m[metric]) for m in ms]

    @property
    def n(self) -> int:
        return len(self.metrics)

    @property
    def successes(self) -> int:
        return sum(1 for m in self.metrics if m["success"])

    def impacts(self) -> list[float]:
        return [v for m in self.metrics for v in m["impact_speeds"]]


def group(jobs, results: dict[str, dict], key_of) -> dict[tuple, Group]:
    """Results grouped by the tag without its trial index, in job order."""
    out: dict[tuple, Group] = {}
    for j in jobs:
        res = results[key_of(j.spec)]
        g = out.setdefault(j.tag[:-1], Group([], []))
        g.metrics.append(res["metrics"])
        g.timing.append(res["timing"]["decide_us"])
    return out


def mean_ci(xs: Sequence[float]) -> tuple[float, float, float]:
    if not xs:
        return (math.nan, math.nan, math.nan)
    return mean_ci95(xs)


def summary_rows(groups: dict[tuple, Group], prefix: str) -> list[list]:
    rows = []
    for tag, g in groups.items():
        if tag[0] != prefix:
            continue
        s_lo, s_hi = wilson_ci95(g.successes, g.n)
        col = mean_ci(g.values("collisions"))
        path = mean_ci(g.values("path_length_m"))
        tm = mean_ci(g.values("time_s", successful_only=True))
        cv = mean_ci(g.values("curvature_var"))
        imp = g.impacts()
        low = sum(1 for v in imp if v < 0.10) / len(imp) if imp else math.nan
        mem = max(int(m["memory_bytes"]) for m in g.metrics)
        rows.append([*tag[1:], g.n, g.successes / g.n, s_lo, s_hi, *col, *path, *tm, *cv, len(imp), low, mem])
    return rows


SUMMARY_HEADER = ["success_rate", "success_ci_lo", "success_ci_hi", "collisions_mean", "collisions_ci_lo",
                  "collisions_ci_hi", "path_m_mean", "path_m_ci_lo", "path_m_ci_hi", "time_s_mean_successful",
                  "time_s_ci_lo", "time_s_ci_hi", "curvature_var_mean", "curvature_var_ci_lo", "curvature_var_ci_hi",
                  "contacts", "low_speed_share", "memory_bytes"]


def energy_rows(groups: dict[tuple, Group]) -> list[list]:
    """Energy per episode, mean and peak power, peak motor current and battery life (docs/energy.md).

    Mean power is all trials' energy over all their time, the figure a battery sees.
    """
    rows = []
    for tag, g in groups.items():
        if tag[0] != "main":
            continue
        e = mean_ci(g.values("energy_j"))
        watts = sum(g.values("energy_j")) / max(1e-12, sum(g.values("time_s")))
        rows.append([*tag[1:], g.n, *e, watts, max(g.values("peak_power_w")), max(g.values("peak_current_a")),
                     DEFAULT_MODEL.battery_life_h(watts)])
    return rows


ENERGY_HEADER = ["scenario", "controller", "n", "energy_j_mean", "energy_j_ci_lo", "energy_j_ci_hi", "mean_power_w",
                 "peak_power_w", "peak_current_a", "battery_life_h"]


def claim_rows(groups: dict[tuple, Group]) -> list[list]:
    rows = []
    for scen, metric, a, b, paper in CLAIMS:
        ga, gb = groups.get(("main", scen, a)), groups.get(("main", scen, b))
        if ga is None or gb is None:
            continue
        xa = [float(m[metric]) for m in ga.metrics]
        xb = [float(m[metric]) for m in gb.metrics]
        with warnings.catch_warnings():  # near-identical samples: scipy warns, the result stands
            warnings.simplefilter("ignore", RuntimeWarning)
            w = welch(xa, xb)
        rows.append([scen, metric, a, b, w.mean_a, w.mean_b, w.t, w.df, w.p, w.diff_ci95[0], w.diff_ci95[1],
                     w.hedges_g, paper])
    return rows


CLAIM_HEADER = ["scenario", "metric", "a", "b", "mean_a", "mean_b", "t", "df", "p", "diff_ci_lo", "diff_ci_hi",
                "hedges_g", "paper"]


def failure_rows(groups: dict[tuple, Group]) -> list[list]:
    """Paper 4.4: of the failed episodes with a contact, how many only ever touched slowly."""
    rows = []
    for tag, g in groups.items():
        if tag[0] != "main":
            continue
        failed = [m for m in g.metrics if not m["success"]]
        touched = [m for m in failed if m["impact_speeds"]]
        gentle = [m for m in touched if max(m["impact_speeds"]) < 0.10]
        rows.append([tag[1], tag[2], len(failed), len(touched), len(gentle),
                     len(gentle) / len(touched) if touched else math.nan])
    return rows


FAILURE_HEADER = ["scenario", "controller", "failures", "failures_with_contact", "only_low_speed_contacts",
                  "low_speed_share_of_failures"]


# --------------------------------------------------------------------------- Table 1

def table1_rows(log_text: str) -> list[list]:
    """The paper's episode ranges (scaled to the episodes actually run when fewer than 5,000)."""
    rows = trainlog.from_csv(log_text)
    n = len(rows)
    out = []
    for first, last, *paper in PAPER_TABLE1:
        lo, hi = round(max(first - 1, 0) / 5000 * n), round(last / 5000 * n)
        part = rows[lo:hi]
        if not part:
            continue
        k = len(part)
        out.append([f"{lo + 1}-{hi}", k,
                    sum(r.collisions for r in part) / k,
                    sum(r.path_length_m for r in part) / k,
                    float(part[-1].stability_pct),
                    sum(r.success for r in part) / k,
                    sum(r.reward for r in part) / k,
                    *paper])
    return out


TABLE1_HEADER = ["episodes", "n", "collisions_per_episode", "path_length_m", "q_stability_pct_at_end",
                 "success_rate", "reward_mean", "paper_collisions", "paper_path_length_m", "paper_q_stability_pct"]


# --------------------------------------------------------------------------- Table 2

def table2_rows(groups: dict[tuple, Group], scenario: str, controllers: Sequence[str]) -> tuple[list, list]:
    rows, timing = [], []
    for c in controllers:
        g = groups.get(("main", scenario, c))
        if g is None:
            continue
        paper = PAPER_TABLE2.get(c, ("", "", "", ""))
        mem = max(int(m["memory_bytes"]) for m in g.metrics)
        col = mean_ci(g.values("collisions"))
        rows.append([c, g.successes / g.n, mem, col[0], col[1], col[2], *paper])
        us = float(np.mean(g.timing))
        timing.append([c, us, float(np.percentile(g.timing, 95)), 100.0 * us / TICK_US, paper[2]])
    return rows, timing


TABLE2_HEADER = ["controller", "success_rate", "memory_bytes", "collisions_mean", "collisions_ci_lo",
                 "collisions_ci_hi", "paper_success_pct", "paper_memory_KB_as_printed", "paper_cpu_pct",
                 "paper_collisions"]
TABLE2_TIMING_HEADER = ["controller", "decide_us_mean", "decide_us_p95_of_episode_means", "pct_of_20ms_tick",
                        "paper_cpu_pct"]


# --------------------------------------------------------------------------- markdown

def sweep_table(groups) -> list[list]:
    rows = []
    for tag, g in sorted(((t, g) for t, g in groups.items() if t[0] == "sweep"), key=lambda x: (x[0][1], x[0][2])):
        lo, hi = wilson_ci95(g.successes, g.n)
        rows.append([tag[1], tag[2], g.n, g.successes / g.n, lo, hi, mean_ci(g.values("collisions"))[0]])
    return rows


SWEEP_HEADER = ["noise_pct", "controller", "n", "success_rate", "success_ci_lo", "success_ci_hi", "collisions_mean"]


def gen_table(jobs, results, key_of) -> list[list]:
    buckets: dict[tuple, list[dict]] = defaultdict(list)
    for j in jobs:
        if j.tag[0] != "gen":
            continue
        m = results[key_of(j.spec)]["metrics"]
        buckets[(j.tag[1], j.tag[2])].append(m)
    rows = []
    for (which, ctrl), ms in buckets.items():
        n = len(ms)
        s = sum(1 for m in ms if m["success"])
        lo, hi = wilson_ci95(s, n)
        col = mean_ci([float(m["collisions"]) for m in ms])
        rows.append([which, ctrl, n, s / n, lo, hi, *col])
    return rows


GEN_HEADER = ["layouts", "controller", "n", "success_rate", "success_ci_lo", "success_ci_hi", "collisions_mean",
              "collisions_ci_lo", "collisions_ci_hi"]
