"""The odometry calibration's fit (``bvq calibrate --odometry``): each wheel's effective radius
and the track, from runs whose encoder counts were logged and whose true end was measured.

The procedure is UMBmark's (Borenstein & Feng 1996): a square driven clockwise and
counter-clockwise by the robot's own odometry, where it truly stopped measured from the start
mark; the two directions separate the wheels' ratio (its error curves every leg the same way)
from the track (its error turns every corner too far or too short, with the direction's sign).
A square alone cannot see both wheels being too large by the same factor (a scaled square
closes too), so a straight run, measured the same way, gives the scale.

The fit is better than UMBmark's closed-form one (its centroids and small-angle formulas): the
board logs every tick's counts, so the true path under candidate radii and track is the
odometry's integration with those values, exactly, whatever the driver did; the fit is the
least-squares one over every measured end (both coordinates of every run, each measured to a
few mm), which also holds for the large errors (a 3 % wheel turns a 2 m leg by 0.4 rad) where
the small-angle formulas fail. Its uncertainty is the Gauss-Newton covariance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from bvq.errors import BvqError
from bvq.pipeline.targets import TICK_HZ
from bvq.robot.profile import OdometryCal, validate

#: fewest runs of each kind the fit needs to tell the three numbers apart
MIN_RUNS = {"ccw": 1, "cw": 1, "straight": 1}
KINDS = tuple(MIN_RUNS)


@dataclass(frozen=True)
class Measured:
    """One run: its kind, each tick's wheel motion in counts (or duty counts), its measured end."""

    kind: str
    dl: np.ndarray
    dr: np.ndarray
    end_mm: tuple[float, float]  #: where it truly stopped, in the start pose's frame (x ahead, y left)


@dataclass(frozen=True)
class Wheels:
    """What the odometry takes: mm one unit moves each wheel, and the track (mm)."""

    m_left: float
    m_right: float
    track: float


@dataclass(frozen=True)
class Fitted:
    wheels: Wheels
    sigma: tuple[float, float, float]  #: 1-sigma of each fitted number, relative (1e-3: 0.1 %)
    residuals_mm: list[float]  #: each run's distance from its measured end to the fit's
    before_mm: list[float]  #: the same for the believed wheels


def increments(counts, open_loop: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Each tick's motion from a log of counters (uint16, wrapping: differences as int16), or
    ``open_loop`` a log of the duties driven, which are the motion already."""
    a = np.asarray(counts, dtype=np.int64)
    if open_loop:
        return a[1:, 0], a[1:, 1]
    d = (np.diff(a, axis=0) + 0x8000) % 0x10000 - 0x8000
    return d[:, 0], d[:, 1]


def end_of(run: Measured, w: Wheels) -> tuple[float, float]:
    """Where the run ends when the wheels are ``w``: the odometry's midpoint integration in floats."""
    sl, sr = run.dl * w.m_left, run.dr * w.m_right
    dth = (sr - sl) / w.track
    th = np.cumsum(dth) - dth / 2.0
    d = (sl + sr) / 2.0
    return float(np.sum(d * np.cos(th))), float(np.sum(d * np.sin(th)))


def check_runs(runs: list[Measured]) -> None:
    """Enough runs of every kind, each with motion: one line naming what is missing."""
    for kind, need in MIN_RUNS.items():
        have = sum(r.kind == kind for r in runs)
        if have < need:
            raise BvqError(f"odometry calibration: {need} {kind} run{'s' if need > 1 else ''} needed, got {have} "
                           "(a square each way and a straight run)")
    for i, r in enumerate(runs):
        if r.kind not in KINDS:
            raise BvqError(f"odometry calibration: run {i + 1}: kind must be one of {', '.join(KINDS)}, got {r.kind!r}")
        if not (np.any(r.dl) and np.any(r.dr)):
            raise BvqError(f"odometry calibration: run {i + 1} ({r.kind}): a wheel never moved: no counts logged")


def fit(runs: list[Measured], believed: Wheels) -> Fitted:
    """The wheels whose integration best meets every measured end (least squares, in mm)."""
    check_runs(runs)
    meas = np.array([r.end_mm for r in runs], dtype=float)

    def wheels(p) -> Wheels:
        return Wheels(believed.m_left * p[0], believed.m_right * p[1], believed.track * p[2])

    def resid(p):
        return (np.array([end_of(r, wheels(p)) for r in runs]) - meas).ravel()

    sol = least_squares(resid, np.ones(3), x_scale=np.full(3, 0.01), xtol=1e-12, ftol=1e-12, gtol=1e-12)
    if not sol.success or not np.all(np.isfinite(sol.x)):
        raise BvqError(f"odometry calibration: the fit did not converge ({sol.message})")
    dof = max(1, meas.size - 3)
    s2 = float(sol.fun @ sol.fun) / dof
    try:
        cov = np.linalg.inv(sol.jac.T @ sol.jac) * s2
    except np.linalg.LinAlgError:
        raise BvqError("odometry calibration: the runs cannot tell the wheels and the track apart "
                       "(drive a square each way and a straight run)") from None
    per_run = np.hypot(*(sol.fun.reshape(-1, 2).T)).tolist()
    before = np.hypot(*(resid(np.ones(3)).reshape(-1, 2).T)).tolist()
    sig = tuple(float(math.sqrt(max(0.0, cov[i, i]))) for i in range(3))
    return Fitted(wheels(sol.x), sig, per_run, before)


def believed(robot, pwm_max: int) -> Wheels:
    """The wheels ``robot``'s odometry takes (its ``[odometry]`` calibration, else its drive)."""
    left, right, track = robot.odometry_wheels()
    return Wheels(_per_unit(robot, left, pwm_max), _per_unit(robot, right, pwm_max), track)


def _per_unit(robot, radius_mm: float, pwm_max: int) -> float:
    """mm a wheel of ``radius_mm`` moves per count (encoders) or per duty count for one tick."""
    if robot.has_encoders:
        return 2 * math.pi * radius_mm / robot.encoders.counts_per_rev
    return robot.drive.max_speed_mps * 1000 / TICK_HZ / pwm_max * radius_mm / robot.drive.wheel_radius_mm


def calibrated(robot, w: Wheels, pwm_max: int):
    """``robot`` with its ``[odometry]`` set to the wheels ``w`` (radii in mm, 4 decimals), checked."""
    unit = _per_unit(robot, robot.drive.wheel_radius_mm, pwm_max)
    r = robot.drive.wheel_radius_mm
    cal = OdometryCal(round(float(r * w.m_left / unit), 4), round(float(r * w.m_right / unit), 4),
                      round(float(w.track), 3))
    return validate(replace(robot, odometry=cal))
