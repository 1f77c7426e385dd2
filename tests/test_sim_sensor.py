"""The simulated Sharp GP2Y0A21 path: ray -> voltage (+noise) -> ADC -> the firmware LUT."""

from __future__ import annotations

import math
import statistics
from dataclasses import replace

import pytest

from bvq.boards import target_of
from bvq.pipeline import reference, sharp
from bvq.sim import World, load_config

DATASHEET = dict(zip(sharp.DATASHEET_CM, sharp.DATASHEET_V))


def _facing_wall_world(noise_pct=0.0, target="arduino-mega"):
    cfg = load_config("static")
    cfg = replace(
        cfg,
        robot=replace(cfg.robot, sensor_angle_deg=0.0, sensor_mount_deg=0.0),  # both beams straight ahead
        maze=replace(cfg.maze, density=0.0),
        sensor=replace(cfg.sensor, noise_pct=noise_pct, target=target),
    )
    from bvq.pipeline.spec import build_pipeline

    w = World(cfg, build_pipeline(target=target_of(target)))
    w.reset(0)
    return w


def _at(w, cm):
    """Place the robot so that its sensor faces sit ``cm`` from the left wall, facing it."""
    return w.place(w.cfg.robot.body_radius_m + cm / 100.0, 2.0, math.pi)


@pytest.mark.parametrize("target", ["arduino-mega", "stm32f103"])
@pytest.mark.parametrize("cm", sharp.DATASHEET_CM)
def test_datasheet_table_through_the_sim_path(cm, target):
    w = _facing_wall_world(target=target)
    s = _at(w, cm)
    t = w.pipeline.target
    assert s.range_left_m == pytest.approx(cm / 100.0, abs=1e-9)
    # The ADC code is the datasheet voltage's code (the knot is exact, up to float rounding) ...
    assert abs(s.adc_left - t.adc_code(DATASHEET[cm])) <= 1
    assert s.adc_left == s.adc_right
    # ... and the firmware LUT turns it back into the distance within its resolution.
    assert abs(s.mm_left - 10 * cm) <= max(8, 0.04 * 10 * cm)


def test_fold_back_under_7cm_reads_far():
    w = _facing_wall_world()
    peak = _at(w, 7.0).adc_left
    assert all(_at(w, cm).adc_left < peak for cm in (1.0, 3.0, 5.0, 9.0, 12.0))
    touching = _at(w, 0.5)
    assert touching.mm_left > 300  # the honest ambiguity: touching the wall reads like 40+ cm
    assert touching.adc_left == w.pipeline.target.adc_code(sharp.voltage(0.5))


def test_nothing_in_range_reads_the_floor():
    w = _facing_wall_world()
    s = w.place(0.5, 2.0, 0.0)  # 3.4 m of empty arena ahead: beyond max_range_m
    assert s.range_left_m == w.cfg.sensor.max_range_m
    assert s.adc_left == w.pipeline.target.adc_code(sharp.V_FLOOR)
    assert s.mm_left == 800


def test_noise_is_gaussian_percent_of_the_distance():
    w = _facing_wall_world(noise_pct=5.0)
    _at(w, 30.0)
    mm = []
    for _ in range(4000):
        w._adc_l, _ = w._sample(0)
        mm.append(reference.adc_to_mm(w.pipeline, w._adc_l))
    # 5 % of 300 mm is 15 mm; ADC/LUT quantization adds a little
    assert statistics.mean(mm) == pytest.approx(300, abs=6)
    assert 12 <= statistics.pstdev(mm) <= 20


def test_noise_off_is_exact_and_noise_on_varies():
    quiet, noisy = _facing_wall_world(0.0), _facing_wall_world(5.0)
    assert len({_at(quiet, 25.0).adc_left for _ in range(50)}) == 1
    assert len({_at(noisy, 25.0).adc_left for _ in range(50)}) > 5


def test_beams_are_plus_minus_15_degrees():
    cfg = load_config("static")
    w = World(replace(cfg, maze=replace(cfg.maze, density=0.0)))
    w.reset(0)
    # facing the left wall head-on from x: the beams at +-15 deg see the wall at d/cos(15)
    x = 1.0
    s = w.place(x, 2.0, math.pi)
    r = cfg.robot.body_radius_m
    face_x = x - r * math.cos(math.radians(15))
    expect = face_x / math.cos(math.radians(15))
    assert s.range_left_m == pytest.approx(expect, abs=1e-9) and s.range_right_m == pytest.approx(expect, abs=1e-9)


def test_off_axis_mount_measures_from_the_sensor_face():
    cfg = load_config("static")
    cfg = replace(
        cfg,
        robot=replace(cfg.robot, sensor_angle_deg=0.0, sensor_mount_deg=40.0, sensor_inset_m=0.01),
        maze=replace(cfg.maze, density=0.0),
    )
    w = World(cfg)
    w.reset(0)
    x = 1.0
    s = w.place(x, 2.0, math.pi)  # facing the left wall, beams parallel to the heading
    face = cfg.robot.body_radius_m - 0.01
    expect = x - face * math.cos(math.radians(40))
    assert s.range_left_m == pytest.approx(expect, abs=1e-9) and s.range_right_m == pytest.approx(expect, abs=1e-9)
