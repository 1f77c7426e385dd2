"""EnergyMeter: energy adds up over ticks, peaks are tracked, a stalled robot costs more."""

from types import SimpleNamespace

import pytest

from bvq.sim.energy import EnergyMeter
from bvq.sim.power import DEFAULT_MODEL

DT = 0.02


def fake_world(duty=(0.0, 0.0), omega=(0.0, 0.0)):
    return SimpleNamespace(wheel_duty=duty, wheel_omega=omega, cfg=SimpleNamespace(dt_s=DT))


def test_energy_is_the_sum_of_the_ticks():
    m = EnergyMeter(DEFAULT_MODEL)
    steps = [(0.8, 0.8, 1.0, 1.0), (0.8, 0.8, 2.5, 2.5), (0.5, 0.8, 3.0, 3.5), (0.3, 0.8, 2.0, 4.0)]
    expected, prev = 0.0, (0.0, 0.0)
    for dl, dr, ol, orr in steps:
        p, _ = DEFAULT_MODEL.power(dl, dr, (prev[0] + ol) / 2, (prev[1] + orr) / 2)
        expected += p * DT
        prev = (ol, orr)
        assert m.add(dl, dr, ol, orr, DT) == pytest.approx(m.last_step_j)
    assert m.energy_j == pytest.approx(expected)
    assert m.time_s == pytest.approx(len(steps) * DT)
    assert m.mean_power_w == pytest.approx(expected / (len(steps) * DT))


def test_idle_robot_draws_the_electronics_only():
    m = EnergyMeter(DEFAULT_MODEL)
    for _ in range(50):
        m.update(fake_world())
    assert m.energy_j == pytest.approx(DEFAULT_MODEL.p_const_w * 1.0)
    assert m.peak_current_a == 0.0
    assert DEFAULT_MODEL.battery_life_h(m.mean_power_w) == pytest.approx(11.84 / DEFAULT_MODEL.p_const_w)


def test_stalled_robot_draws_more_than_a_free_one():
    free, stalled = EnergyMeter(DEFAULT_MODEL), EnergyMeter(DEFAULT_MODEL)
    free.start(fake_world(omega=(4.0, 4.0)))
    for _ in range(100):
        free.update(fake_world((0.8, 0.8), (4.0, 4.0)))  # cruising at the forward action
        stalled.update(fake_world((0.8, 0.8), (0.0, 0.0)))  # nose against a wall
    assert stalled.mean_power_w > 2.0 * free.mean_power_w
    assert stalled.peak_current_a == pytest.approx(DEFAULT_MODEL.stall_current(0.8))
    assert stalled.peak_power_w >= stalled.mean_power_w


def test_peak_tracks_the_acceleration_transient():
    m = EnergyMeter(DEFAULT_MODEL)
    om = 0.0
    for _ in range(50):  # first-order wheel, tau 0.1 s, towards 4 rad/s
        om += (4.0 - om) * DT / 0.1
        m.update(fake_world((0.8, 0.8), (om, om)))
    # the first tick is close to stall (mid-tick speed 0.4 rad/s), so it sets the peak
    assert m.peak_current_a == pytest.approx(DEFAULT_MODEL.motor_current(0.8, 0.4), rel=1e-9)
    assert m.peak_power_w > m.mean_power_w


def test_motor_energy_and_high_load_time():
    m = EnergyMeter(DEFAULT_MODEL)
    for _ in range(10):
        m.update(fake_world((0.8, 0.8), (4.0, 4.0)))  # cruising: low current
    assert m.high_load_s == 0.0
    for _ in range(5):
        m.update(fake_world((0.8, 0.8), (0.0, 0.0)))  # stalled: 0.254 A > 0.5 * 0.318 A
    # the first stalled tick is integrated at the mid speed 2 rad/s (0.14 A): four ticks count
    assert m.high_load_s == pytest.approx(4 * DT)
    assert m.motor_energy_j == pytest.approx(m.energy_j - DEFAULT_MODEL.p_const_w * 15 * DT)
