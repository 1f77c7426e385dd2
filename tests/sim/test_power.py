"""The motor/power model against numbers worked out by hand from the datasheet values."""

import math
from dataclasses import replace

import pytest

from bvq.sim.power import (
    DEFAULT_MODEL,
    LIION_2S_2000,
    POLOLU_LP_6V_250,
    TB6612FNG,
    PowerModel,
    battery_life_h,
)

MOTOR = POLOLU_LP_6V_250
# Bare motor at its rated 6 V, no driver resistance, so the datasheet points apply directly.
BARE = PowerModel(driver=replace(TB6612FNG, r_on_ohm=0.0), v_full=6.0)


def test_derived_constants_by_hand():
    assert MOTOR.r_armature == pytest.approx(6.0 / 0.36)  # 16.667 ohm
    # (6 - 0.02 * 16.667) / (54 rpm = 5.6549 rad/s) = 5.6667 / 5.6549
    assert MOTOR.k_wheel == pytest.approx(1.002087, rel=1e-5)
    assert MOTOR.ke_motor == pytest.approx(1.002087 / 248.98, rel=1e-5)
    # 17 kg*mm = 0.16677 N*m over 1.002087 * (0.36 - 0.02)
    assert MOTOR.gearbox_efficiency == pytest.approx(0.48948, rel=1e-4)


def test_no_load_point():
    omega = 54.0 * 2 * math.pi / 60
    assert BARE.motor_current(1.0, omega) == pytest.approx(0.02, rel=1e-9)


def test_stall_point():
    assert BARE.motor_current(1.0, 0.0) == pytest.approx(0.36, rel=1e-9)
    assert BARE.stall_current(0.5) == pytest.approx(0.18)
    # with the TB6612FNG's 0.5 ohm in series: 6 / 17.1667
    with_driver = PowerModel(v_full=6.0)
    assert with_driver.motor_current(1.0, 0.0) == pytest.approx(0.349515, rel=1e-5)


def test_mid_point_matches_datasheet_max_efficiency_point():
    # datasheet "at maximum efficiency": 39 rpm, 0.11 A. By hand: (6 - 1.002087 * 4.08407) / 16.667
    i = BARE.motor_current(1.0, 39.0 * 2 * math.pi / 60)
    assert i == pytest.approx(0.11444, rel=1e-4)
    assert i == pytest.approx(0.11, rel=0.05)


def test_calibration_reaches_top_speed_at_cruise_current():
    m = PowerModel.calibrated(0.3, 0.06, 0.5, rolling_coeff=0.02)
    # rolling torque per wheel 0.02 * 0.5 * 9.81 / 2 * 0.06 = 2.943e-3 N*m -> 6.0 mA extra
    i_cruise = 0.02 + 2.943e-3 / (1.002087 * 0.48948)
    assert i_cruise == pytest.approx(0.0260, abs=1e-4)
    assert m.v_full == pytest.approx(1.002087 * 5.0 + i_cruise * 17.16667, rel=1e-5)  # 5.457 V
    assert m.motor_current(1.0, 5.0) == pytest.approx(i_cruise, rel=1e-6)
    assert m.v_full / LIION_2S_2000.v_nominal == pytest.approx(0.737, abs=1e-3)  # duty cap


def test_regeneration_is_not_credited_but_current_is_reported():
    m = DEFAULT_MODEL
    p, i = m.motor_power(0.3, 4.0)  # wheel still fast after a step down in duty
    assert i < 0
    assert p == 0.0
    total, peak_i = m.power(0.3, 0.3, 4.0, 4.0)
    assert total == pytest.approx(m.p_const_w)
    assert peak_i == pytest.approx(abs(i))


def test_reverse_drive_is_symmetric():
    m = DEFAULT_MODEL
    assert m.motor_power(-0.8, -4.0) == pytest.approx(tuple(x * s for x, s in zip(m.motor_power(0.8, 4.0), (1, -1))))


def test_stall_draws_more_than_cruising():
    m = DEFAULT_MODEL
    free, i_free = m.power(0.8, 0.8, 4.0, 4.0)
    stall, i_stall = m.power(0.8, 0.8, 0.0, 0.0)
    assert stall > 2 * free
    assert i_stall == pytest.approx(m.stall_current(0.8))
    assert i_stall > 10 * i_free


def test_constant_draw_by_hand():
    # (70 + 2 * 30 + 1.5) mA at 7.4 V
    assert DEFAULT_MODEL.p_const_w == pytest.approx(0.1315 * 7.4)
    assert DEFAULT_MODEL.power(0, 0, 0, 0) == (pytest.approx(0.9731), 0.0)


def test_battery_life_arithmetic():
    assert LIION_2S_2000.usable_wh == pytest.approx(2.0 * 7.4 * 0.8)  # 11.84 Wh
    assert battery_life_h(LIION_2S_2000, 11.84 / 6.0) == pytest.approx(6.0)
    assert battery_life_h(LIION_2S_2000, 1.0) == pytest.approx(11.84)
    assert battery_life_h(LIION_2S_2000, 0.0) == math.inf
    assert DEFAULT_MODEL.battery_life_h(2.368) == pytest.approx(5.0)
