"""The odometry calibration's fit (bvq.robot.umbmark): it recovers known wheels from runs whose
true ends follow from them, and refuses runs that cannot tell the three numbers apart."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bvq.errors import BvqError
from bvq.robot import DEFAULT
from bvq.robot.umbmark import Measured, Wheels, believed, calibrated, end_of, fit, increments

M = 2 * math.pi * 60.0 / 1493.88  #: the shipped wheel's mm per count


def _square(sign: float, side_counts: int = 8000, turn_counts: int = 467) -> tuple[np.ndarray, np.ndarray]:
    """Counts of a square (``sign`` +1 counter-clockwise): 4 legs of 20 counts a tick, then a
    quarter turn in place, as a board would count them."""
    dl, dr = [], []
    for _ in range(4):
        dl += [20] * (side_counts // 20)
        dr += [20] * (side_counts // 20)
        dl += [-int(sign) * 5] * (turn_counts // 5)
        dr += [int(sign) * 5] * (turn_counts // 5)
    return np.array(dl), np.array(dr)


def _runs(true: Wheels) -> list[Measured]:
    out = []
    for kind, sign in (("ccw", 1.0), ("cw", -1.0)):
        dl, dr = _square(sign)
        out.append(Measured(kind, dl, dr, end_of(Measured(kind, dl, dr, (0, 0)), true)))
    dl = dr = np.full(400, 20)
    out.append(Measured("straight", dl, dr, end_of(Measured("straight", dl, dr, (0, 0)), true)))
    return out


def test_the_fit_recovers_known_wheels_and_track():
    true = Wheels(M * 1.027, M * 0.982, 150.0 * 0.955)
    got = fit(_runs(true), Wheels(M, M, 150.0))
    w = got.wheels
    assert w.m_left == pytest.approx(true.m_left, rel=1e-6) and w.m_right == pytest.approx(true.m_right, rel=1e-6)
    assert w.track == pytest.approx(true.track, rel=1e-6)
    assert max(got.residuals_mm) < 1e-3 and min(got.before_mm) > 50


def test_a_square_alone_cannot_see_the_scale():
    runs = [r for r in _runs(Wheels(M * 1.02, M * 1.02, 150.0)) if r.kind != "straight"]
    with pytest.raises(BvqError, match="1 straight run needed"):
        fit(runs, Wheels(M, M, 150.0))


def test_a_run_without_motion_is_refused():
    runs = _runs(Wheels(M, M, 150.0))
    runs[0] = Measured("ccw", np.zeros(5, int), np.zeros(5, int), (0.0, 0.0))
    with pytest.raises(BvqError, match="run 1 .ccw.: a wheel never moved"):
        fit(runs, Wheels(M, M, 150.0))


def test_counters_wrap_like_the_boards():
    dl, dr = increments([(65530, 10), (4, 65535), (20, 3)])
    assert dl.tolist() == [10, 16] and dr.tolist() == [-11, 4]


def test_calibrated_profile_holds_the_wheels_in_mm():
    cal = calibrated(DEFAULT, Wheels(M * 1.01, M * 0.99, 152.5), 255)
    assert (cal.odometry.wheel_radius_left_mm, cal.odometry.wheel_radius_right_mm, cal.odometry.track_mm) == \
        (60.6, 59.4, 152.5)
    b = believed(cal, 255)
    assert b.m_left == pytest.approx(M * 1.01) and b.track == 152.5
