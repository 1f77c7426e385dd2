"""Our statistics agree with scipy and with textbook values on known data."""

import math

import numpy as np
import pytest
from scipy import stats as sps

from bvq.stats import mean_ci95, welch, wilson_ci95


def test_welch_matches_scipy_and_hand_df():
    rng = np.random.default_rng(3)
    a, b = rng.normal(1.0, 1.0, 40), rng.normal(0.4, 2.0, 25)
    w = welch(a, b)
    ref = sps.ttest_ind(a, b, equal_var=False)
    assert w.t == pytest.approx(ref.statistic) and w.p == pytest.approx(ref.pvalue)
    va, vb = a.var(ddof=1) / 40, b.var(ddof=1) / 25
    assert w.df == pytest.approx((va + vb) ** 2 / (va**2 / 39 + vb**2 / 24))
    lo, hi = w.diff_ci95
    assert lo < a.mean() - b.mean() < hi


def test_welch_known_textbook_case():
    # equal n, equal variance: Welch's t equals Student's t
    a, b = [1, 2, 3, 4, 5], [3, 4, 5, 6, 7]
    w = welch(a, b)
    assert w.t == pytest.approx(-2.0) and w.df == pytest.approx(8.0)
    assert w.p == pytest.approx(2 * sps.t.sf(2.0, 8))
    assert w.hedges_g == pytest.approx(-2 / math.sqrt(2.5) * (1 - 3 / 31))


def test_welch_constant_groups():
    assert welch([1, 1, 1], [1, 1]).p == 1.0
    assert welch([1, 1, 1], [2, 2]).p == 0.0
    with pytest.raises(ValueError):
        welch([1], [1, 2])


def test_confidence_intervals():
    m, lo, hi = mean_ci95([2.0, 4.0, 6.0])
    assert m == 4.0 and hi - m == pytest.approx(sps.t.ppf(0.975, 2) * 2 / math.sqrt(3))
    lo, hi = wilson_ci95(0, 100)
    assert lo == pytest.approx(0.0, abs=1e-12) and 0.03 < hi < 0.04
    lo, hi = wilson_ci95(90, 100)
    assert lo == pytest.approx(0.8256, abs=1e-3) and hi == pytest.approx(0.9448, abs=1e-3)


def test_iqm_is_the_mean_of_the_middle_half():
    from bvq.stats import iqm

    assert iqm([0.0, 0.9, 0.91, 0.92, 0.93, 0.94, 0.95, 10.0]) == pytest.approx((0.91 + 0.92 + 0.93 + 0.94) / 4)
    assert iqm([5.0] * 4) == 5.0


def test_iqm_ci_is_stratified_and_seeded():
    from bvq.stats import iqm_ci95

    runs = [[0.80, 0.85, 0.90, 0.95, 0.97], [0.50, 0.55, 0.60, 0.65, 0.70]]
    point, lo, hi = iqm_ci95(runs, seed=3)
    assert lo < point < hi and iqm_ci95(runs, seed=3) == (point, lo, hi)
    # a task with all runs equal cannot move: resampled within tasks, the CI stays at that value
    assert iqm_ci95([[0.7] * 5]) == pytest.approx((0.7, 0.7, 0.7))
    # more runs of the same spread: a narrower interval
    _, lo2, hi2 = iqm_ci95([r * 6 for r in runs], seed=3)
    assert hi2 - lo2 < hi - lo
    with pytest.raises(ValueError):
        iqm_ci95([[0.5], []])


def test_probability_of_improvement_counts_pairs_and_ties_half():
    from bvq.stats import prob_improvement

    assert prob_improvement([[1.0, 0.0]], [[0.5, 0.5]]) == 0.5
    assert prob_improvement([[0.9, 0.95]], [[0.9, 0.5]]) == pytest.approx((0.5 + 1 + 1 + 1) / 4)
    x, y = [[0.1, 0.7, 0.3]], [[0.2, 0.7, 0.9]]
    assert prob_improvement(x, y) + prob_improvement(y, x) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        prob_improvement([[1.0]], [])
