"""The odometry calibration against the simulator (bvq.sim.square): the board's odometry drives
UMBmark's squares, and the fit recovers the simulated unit's wheels and track."""

from __future__ import annotations

import math

import pytest

from bvq.robot import DEFAULT
from bvq.sim import load_config
from bvq.sim.config import apply_overrides
from bvq.sim.square import Plan, calibrate, drive

ERRS = {"wheel_scale_left": 0.025, "wheel_scale_right": -0.012, "track_scale": 0.04}


def test_the_nominal_robot_closes_its_squares():
    for kind in ("ccw", "cw"):
        run = drive(load_config("static"), DEFAULT, kind, 1500.0)
        assert math.hypot(*run.true_end_mm) < 5 and math.hypot(*run.board_end_mm) < 3


def test_a_unit_with_wheel_and_track_errors_is_calibrated_and_then_closes_its_square():
    cfg = apply_overrides(load_config("static"), {"reality": ERRS})
    before = drive(cfg, DEFAULT, "ccw", 1500.0)
    _, cal = calibrate(cfg, DEFAULT, Plan(side_mm=1500.0, each=2, straight=1, error_mm=5.0), seed=1)
    o = cal.odometry
    assert o.wheel_radius_left_mm == pytest.approx(60 * 1.025, rel=3e-3)
    assert o.wheel_radius_right_mm == pytest.approx(60 * 0.988, rel=3e-3)
    assert o.track_mm == pytest.approx(150 * 1.04, rel=3e-3)
    assert (o.wheel_radius_right_mm / o.wheel_radius_left_mm) == pytest.approx(0.988 / 1.025, rel=5e-4)
    after = drive(cfg, cal, "ccw", 1500.0)
    assert math.hypot(*before.true_end_mm) > 300 and math.hypot(*after.true_end_mm) < 20
