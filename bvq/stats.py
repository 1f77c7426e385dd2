"""Two-sample statistics for the reports: Welch's t-test, effect size, confidence intervals.

A leaf (numpy and scipy only), so training, evaluation and the CLI can all use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import stats as sps


@dataclass(frozen=True)
class Welch:
    """Welch's unequal-variance t-test of mean(a) - mean(b), two-tailed."""

    mean_a: float
    mean_b: float
    t: float
    df: float
    p: float
    diff_ci95: tuple[float, float]  #: 95% CI of mean(a) - mean(b) (Welch df)
    hedges_g: float  #: standardized effect size, small-sample corrected

    def summary(self) -> str:
        lo, hi = self.diff_ci95
        return (
            f"t({self.df:.1f}) = {self.t:.2f}, p = {format_p(self.p)}, "
            f"diff {self.mean_a - self.mean_b:+.3g} [95% CI {lo:+.3g}, {hi:+.3g}], g = {self.hedges_g:.2f}"
        )


def format_p(p: float) -> str:
    if math.isnan(p):
        return "n/a"
    return f"{p:.3g}" if p >= 1e-4 else f"{p:.1e}"


def welch(a: Sequence[float], b: Sequence[float]) -> Welch:
    """Welch's t-test. Two constant samples give t = 0, p = 1 when equal and p = 0 when not."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    nx, ny = len(x), len(y)
    if nx < 2 or ny < 2:
        raise ValueError("Welch's t-test needs at least two values per group")
    mx, my = float(x.mean()), float(y.mean())
    vx, vy = float(x.var(ddof=1)), float(y.var(ddof=1))
    se2 = vx / nx + vy / ny
    diff = mx - my
    if se2 == 0.0:
        p = 1.0 if diff == 0 else 0.0
        t = 0.0 if diff == 0 else math.copysign(math.inf, diff)
        return Welch(mx, my, t, float(nx + ny - 2), p, (diff, diff), 0.0)
    # t and p from the moments above: scipy's ttest_ind would recompute them and warn of
    # cancellation on near-identical samples (paired runs of near-identical controllers)
    t = diff / math.sqrt(se2)
    df = se2**2 / ((vx / nx) ** 2 / (nx - 1) + (vy / ny) ** 2 / (ny - 1))
    p = float(2.0 * sps.t.sf(abs(t), df))
    half = float(sps.t.ppf(0.975, df)) * math.sqrt(se2)
    pooled = math.sqrt(((nx - 1) * vx + (ny - 1) * vy) / (nx + ny - 2))
    g = (diff / pooled if pooled > 0 else 0.0) * (1 - 3 / (4 * (nx + ny) - 9))
    return Welch(mx, my, t, float(df), p, (diff - half, diff + half), g)


def mean_ci95(a: Sequence[float]) -> tuple[float, float, float]:
    """Mean and its t-based 95% confidence interval."""
    x = np.asarray(a, float)
    m = float(x.mean())
    if len(x) < 2:
        return m, m, m
    half = float(sps.t.ppf(0.975, len(x) - 1)) * float(x.std(ddof=1)) / math.sqrt(len(x))
    return m, m - half, m + half


def wilson_ci95(successes: int, n: int) -> tuple[float, float]:
    """Wilson score interval of a success rate (sane at 0% and 100%, unlike the normal one)."""
    if n == 0:
        return 0.0, 1.0
    z = 1.959963984540054
    phat = successes / n
    denom = 1 + z * z / n
    centre = (phat + z * z / (2 * n)) / denom
    half = z * math.sqrt(phat * (1 - phat) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


# ------------------------------------------------------------ results over training seeds
# A learned figure is a distribution over training seeds (runs), on one or more robots (tasks):
# the interquartile mean with a stratified bootstrap CI and the probability of improvement, as
# rliable (Agarwal et al., 2021, "Deep RL at the edge of the statistical precipice") reports them.


def iqm(x: Sequence[float]) -> float:
    """Interquartile mean: the mean of the middle half (robust to one lucky or broken seed)."""
    return float(sps.trim_mean(np.asarray(x, dtype=float).ravel(), 0.25))


def iqm_ci95(scores: Sequence[Sequence[float]], reps: int = 2000, seed: int = 0) -> tuple[float, float, float]:
    """(IQM, CI low, CI high) of ``scores[task][run]``: each bootstrap draw resamples the runs
    within every task (stratified), so a task with few runs is not drowned by another."""
    tasks = [np.asarray(t, dtype=float) for t in scores]
    if not tasks or any(len(t) == 0 for t in tasks):
        raise ValueError("iqm_ci95 needs at least one run for every task")
    point = iqm(np.concatenate(tasks))
    rng = np.random.default_rng(seed)
    draws = np.empty(reps)
    for i in range(reps):
        draws[i] = iqm(np.concatenate([t[rng.integers(0, len(t), len(t))] for t in tasks]))
    lo, hi = np.percentile(draws, [2.5, 97.5])
    return point, float(lo), float(hi)


def prob_improvement(x: Sequence[Sequence[float]], y: Sequence[Sequence[float]]) -> float:
    """P(X > Y): for each task the chance that a run of X beats a run of Y (ties count half,
    the Mann-Whitney U over n*m), averaged over tasks."""
    if len(x) != len(y) or not x:
        raise ValueError("prob_improvement needs the same tasks, at least one, for both")
    out = []
    for a, b in zip(x, y):
        a, b = np.asarray(a, dtype=float)[:, None], np.asarray(b, dtype=float)[None, :]
        out.append(float(((a > b) + 0.5 * (a == b)).mean()))
    return float(np.mean(out))
