"""Pseudo-realities: each [reality] field changes the simulated robot, never the board's profile."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import replace

import pytest

from bvq.errors import BvqError
from bvq.pipeline import sharp
from bvq.robot import DEFAULT
from bvq.sim import World, load_config
from bvq.sim.config import RealityConfig, SimConfig, apply_overrides
from bvq.sim.realities import MAX_HARSH, perturbed


def _world(robot=DEFAULT, fast=True, scenario="static", **reality) -> World:
    """An empty arena (4 m square) with the given reality."""
    cfg = load_config(scenario)
    cfg = replace(cfg, maze=replace(cfg.maze, density=0.0), reality=replace(cfg.reality, **reality))
    w = World(cfg, robot=robot, fast=fast)
    w.reset(0)
    return w


def _on(board):
    return replace(DEFAULT, board=replace(DEFAULT.board, name=board))


def _drive(w, program):
    """repr of every tick of a scripted drive: ticks, poses, readings, movers, the board's pose."""
    out = []
    for i in range(program):
        out.append((w.step(0.8, 0.5 if (i // 90) % 2 else 0.8), w.pose, w.sense(), w.movers, w.estimated_pose))
    return repr(out)


# ---------------------------------------------------------------- defaults change nothing


@pytest.mark.parametrize("scenario", ["dynamic", "noisy"])
def test_an_explicit_all_default_reality_is_byte_identical_to_none(tmp_path, scenario):
    table = "\n".join(f"{f.name} = {f.default!r}" for f in dataclasses.fields(RealityConfig))
    path = tmp_path / "reality.toml"
    path.write_text(f"[reality]\n{table}\n")
    traces = []
    for cfg in (load_config(scenario), load_config(scenario, path)):
        w = World(cfg, record=True)
        w.reset(5)
        traces.append((_drive(w, 1200), w.trajectory))
    assert traces[0] == traces[1]


def test_fast_and_public_paths_agree_with_every_perturbation_on():
    real = dict(sharp_shift_left_v=0.2, sharp_shift_right_v=-0.1, motor_gain_left=0.9, motor_gain_right=1.1,
                mount_error_left_deg=7.0, mount_error_right_deg=-4.0, floor_friction_scale=0.3)
    traces = []
    for fast in (True, False):
        w = World(apply_overrides(load_config("dynamic"), {"reality": real}), fast=fast)
        w.reset(2)
        traces.append(_drive(w, 800))
    assert traces[0] == traces[1]


# ---------------------------------------------------------------- Sharp curve shift


def _facing_left_wall(w, cm):
    """Both sensors straight ahead from the nose, ``cm`` from the arena's left wall."""
    return w.place(w.robot.radius_m + cm / 100.0, 2.0, math.pi)


def _nose_robot(board="arduino-mega"):
    from bvq.robot.profile import Sensor

    s = replace(DEFAULT.sensors, left=Sensor(0.0, 0.0, 0.0), right=Sensor(0.0, 0.0, 0.0))
    return replace(_on(board), sensors=s)


@pytest.mark.parametrize("fast", [True, False])
def test_a_positive_sharp_shift_reads_nearer_on_that_side_only(fast):
    nominal = _facing_left_wall(_world(_nose_robot(), fast=fast), 40.0)
    shifted = _facing_left_wall(_world(_nose_robot(), fast=fast, sharp_shift_left_v=0.15), 40.0)
    t = _world().pipeline.target
    assert shifted.adc_right == nominal.adc_right
    assert shifted.adc_left == t.adc_code(sharp.voltage(40.0) + 0.15) > nominal.adc_left
    assert shifted.mm_left < nominal.mm_left  # the board's LUT (the typical curve) believes it nearer
    assert shifted.range_left_m == nominal.range_left_m  # the truth is unchanged


def test_the_shifted_voltage_stays_clamped_to_the_adc_range():
    low = _world(sharp_shift_left_v=-0.5).place(0.5, 2.0, 0.0)  # nothing in range: 0.30 V - 0.5 V
    assert low.adc_left == 0 and low.adc_right > 0
    peak = _facing_left_wall(_world(_nose_robot("stm32f103"), sharp_shift_right_v=0.5), sharp.PEAK_CM)
    assert peak.adc_right == 4095 and peak.adc_left < 4095  # 3.65 V into a 3.3 V ADC


@pytest.mark.parametrize("fast", [True, False])
def test_a_sharp_gain_scales_the_typical_output_before_the_shift(fast):
    unit = _facing_left_wall(_world(_nose_robot(), fast=fast, sharp_gain_left=1.1, sharp_shift_left_v=-0.05), 30.0)
    nominal = _facing_left_wall(_world(_nose_robot(), fast=fast), 30.0)
    t = _world().pipeline.target
    assert unit.adc_left == t.adc_code(sharp.voltage(30.0) * 1.1 - 0.05) and unit.adc_right == nominal.adc_right
    far = _world(sharp_gain_right=0.8).place(0.5, 2.0, 0.0)  # nothing in range: the floor scales too
    assert far.adc_right == t.adc_code(sharp.V_FLOOR * 0.8) < far.adc_left


# ---------------------------------------------------------------- track


def test_a_wider_track_turns_slower_and_the_board_believes_the_profile():
    def spin(scale):
        """(true turn, the board's turn) of a second's spin in place, radians."""
        w = _world(track_scale=scale)
        w.place(2.0, 2.0, 0.0)
        for _ in range(50):
            w.step(-0.5, 0.5)
        return math.remainder(w.pose[2], math.tau), w.board.odo.th * math.tau / 2**32

    (true0, est0), (true1, est1) = spin(0.0), spin(0.05)
    assert true1 == pytest.approx(true0 / 1.05, rel=0.01)  # the same wheel travel over a 5 % wider track
    assert est1 == pytest.approx(est0, rel=0.01)  # the encoders count the same: the board turns as before


# ---------------------------------------------------------------- motor gain


def test_a_weaker_left_motor_curves_left_and_its_encoder_counts_the_truth():
    w = _world(motor_gain_left=0.85)
    x0, y0, th0 = w.pose
    for _ in range(150):
        w.step(0.8, 0.8)
    x, y, th = w.pose
    turn = math.remainder(th - th0, math.tau)
    assert turn > 0.4 and -math.sin(th0) * (x - x0) + math.cos(th0) * (y - y0) > 0.1  # counter-clockwise: left
    assert w.wheel_speeds[0] == pytest.approx(0.85 * w.wheel_speeds[1], rel=1e-6)
    s = w.sense()
    assert s.enc_left == pytest.approx(0.85 * s.enc_right, rel=0.01)
    assert math.remainder(w.estimated_pose[2] - th0, math.tau) == pytest.approx(turn, abs=0.02)  # the board sees it


def test_a_stronger_motor_is_faster_at_the_same_duty():
    def speed(gain):
        w = _world(motor_gain_left=gain, motor_gain_right=gain)
        w.place(0.5, 2.0, 0.0)
        for _ in range(100):
            w.step(0.5, 0.5)
        return w.velocity[0]

    assert speed(1.2) == pytest.approx(1.2 * speed(1.0), rel=1e-3)


# ---------------------------------------------------------------- mount error


def test_a_mount_error_turns_the_ray_onto_a_wall_the_profile_misses():
    """Driving along the bottom wall 0.5 m from it: the right ray at -15 deg meets it 1.8 m
    away (out of range); turned 20 deg further right it sees it, and by exact geometry."""
    x, y = 1.0, 0.5
    nominal = _world().place(x, y, 0.0)
    assert nominal.range_right_m == 1.5 and nominal.adc_right == _world().pipeline.target.adc_code(sharp.V_FLOOR)
    w = _world(mount_error_right_deg=-20.0)
    s = w.place(x, y, 0.0)
    a = math.radians(-35.0)
    assert s.range_right_m == pytest.approx((y + w.robot.radius_m * math.sin(a)) / -math.sin(a), abs=1e-6)
    assert s.range_left_m == nominal.range_left_m and s.adc_right > nominal.adc_right
    assert w.robot == DEFAULT  # the board's profile is untouched


def test_a_mount_error_turns_every_ray_of_a_cone():
    cone = replace(DEFAULT, sensors=replace(DEFAULT.sensors, beam="cone"))
    e = math.radians(6.0)
    base, turned = _world(cone).sensor_rays(), _world(cone, mount_error_left_deg=6.0).sensor_rays()
    for i, ((p0, d0), (p1, d1)) in enumerate(zip(base, turned)):
        k = e if i < DEFAULT.sensors.cone_rays else 0.0
        assert math.atan2(d1[1], d1[0]) - math.atan2(d0[1], d0[0]) == pytest.approx(k, abs=1e-12)
        assert math.atan2(p1[1], p1[0]) - math.atan2(p0[1], p0[0]) == pytest.approx(k, abs=1e-12)


# ---------------------------------------------------------------- floor friction


def _start_speed(scale):
    w = _world(floor_friction_scale=scale)
    w.place(0.5, 2.0, 0.0)
    for _ in range(5):
        w.step(1.0, 1.0)
    return w.velocity[0], w.wheel_speeds[0]


def test_a_slippery_floor_slips_only_beyond_the_motor_lags_acceleration():
    """A full-duty start asks 0.3 m/s * (1 - e^-0.2) / 20 ms = 2.7 m/s^2 at most: the 0.8 * g
    floor holds it down to a scale of 2.7 / (0.8 * 9.81) = 0.35; below that the chassis falls
    behind its wheels at the traction limit while the rim speed (what the encoders count) runs on."""
    v1, rim = _start_speed(1.0)
    assert v1 == pytest.approx(rim, rel=1e-3)
    assert _start_speed(0.45)[0] == pytest.approx(v1, rel=1e-3)
    v, rim = _start_speed(0.2)
    assert v == pytest.approx(0.8 * 0.2 * 9.81 * 5 * 0.02, rel=1e-6) and v < 0.85 * rim


def test_a_slippery_floor_makes_the_encoder_odometry_err():
    """Hard reversals and spins: the wheels slip, the encoders count the rim travel."""
    program = [(50, 1, 1), (10, -1, -1), (15, -1, 1), (15, 1, -1), (20, 1, 1), (5, -1, -1), (10, 1, -1)] * 3

    def err(scale):
        w = _world(floor_friction_scale=scale)
        for n, left, right in program:
            for _ in range(n):
                w.step(left, right)
        return w.odometry_error_m

    assert err(0.3) > 5 * err(1.0) + 0.02


# ---------------------------------------------------------------- ranges


@pytest.mark.parametrize("key, value, message", [
    ("sharp_shift_left_v", 0.6, "config: reality.sharp_shift_left_v must be within [-0.5, 0.5] V, got 0.6"),
    ("motor_gain_right", 0.4, "config: reality.motor_gain_right must be within [0.5, 1.5], got 0.4"),
    ("mount_error_left_deg", -25, "config: reality.mount_error_left_deg must be within [-20, 20] deg, got -25.0"),
    ("floor_friction_scale", 0.0, "config: reality.floor_friction_scale must be within [0.05, 1.5], got 0.0"),
])
def test_out_of_range_is_one_line(tmp_path, key, value, message):
    path = tmp_path / "bad.toml"
    path.write_text(f"[reality]\n{key} = {value}\n")
    with pytest.raises(BvqError) as e:
        load_config("static", path)
    assert str(e.value) == message


# ---------------------------------------------------------------- the study helper


def test_perturbed_robots_are_reproducible_named_and_valid():
    robots = perturbed(12, seed=3)
    assert robots == perturbed(12, seed=3) and robots[:10] == perturbed(10, seed=3)
    assert robots[5:] != perturbed(12, seed=4)[5:]
    names = [name for name, _ in robots]
    assert len(set(names)) == 12 and names[:2] == ["left motor -15 %", "sharp +0.15 V both"]
    assert "slippery floor x0.3" in names
    for _, over in robots:
        assert set(over) == {"reality"}
        cfg = apply_overrides(SimConfig(), over)
        r = cfg.reality
        assert max(abs(r.sharp_shift_left_v), abs(r.sharp_shift_right_v)) <= 0.15
        assert max(abs(r.mount_error_left_deg), abs(r.mount_error_right_deg)) <= 5.0
        assert 0.85 <= min(r.motor_gain_left, r.motor_gain_right) <= max(r.motor_gain_left, r.motor_gain_right) <= 1.15
        assert r.floor_friction_scale == 1.0 or 0.3 <= r.floor_friction_scale <= 1.0
    for _, over in robots[5:]:  # drawn: one motor off by 10-15 %
        gains = sorted((over["reality"].get("motor_gain_left", 1.0), over["reality"].get("motor_gain_right", 1.0)))
        off = gains[0] if gains[1] == 1.0 else gains[1]
        assert 0.10 <= abs(off - 1.0) <= 0.15 + 1e-9


def test_harsh_scales_the_errors_and_is_bounded():
    mild, harsh = perturbed(8, seed=1, harsh=1.0), perturbed(8, seed=1, harsh=2.0)
    assert harsh[0] == ("left motor -30 %", {"reality": {"motor_gain_left": 0.7}})
    assert harsh[7][1]["reality"]["mount_error_left_deg"] == pytest.approx(
        2 * mild[7][1]["reality"]["mount_error_left_deg"], abs=0.011)
    perturbed(30, seed=0, harsh=MAX_HARSH)  # every draw still inside the ranges
    with pytest.raises(BvqError, match=r"^realities: harsh must be within \[0, 3\], got 3.5$"):
        perturbed(3, seed=0, harsh=3.5)
    with pytest.raises(BvqError, match="^realities: n must be"):
        perturbed(-1, seed=0)
