"""The simulated Sharp GP2Y0A21 path: ray -> voltage (+noise) -> ADC -> the firmware LUT."""

from __future__ import annotations

import math
import statistics
from dataclasses import replace

import pytest

from bvq.pipeline import reference, sharp
from bvq.robot import DEFAULT
from bvq.robot.profile import Sensor
from bvq.sim import World, load_config

DATASHEET = dict(zip(sharp.DATASHEET_CM, sharp.DATASHEET_V))


def robot_with(mount=15.0, look=15.0, inset=0.0, board="arduino-mega", **sensors):
    """The shipped robot with symmetric sensors (left at +mount/+look, right mirrored)."""
    s = replace(DEFAULT.sensors, left=Sensor(mount, look, inset), right=Sensor(-mount, -look, inset), **sensors)
    return replace(DEFAULT, sensors=s, board=replace(DEFAULT.board, name=board))


def _facing_wall_world(noise_pct=0.0, target="arduino-mega"):
    cfg = load_config("static")
    cfg = replace(cfg, maze=replace(cfg.maze, density=0.0), sensor=replace(cfg.sensor, noise_pct=noise_pct))
    w = World(cfg, robot=robot_with(0.0, 0.0, board=target))  # both beams straight ahead from the nose
    w.reset(0)
    return w


def _at(w, cm):
    """Place the robot so that its sensor faces sit ``cm`` from the left wall, facing it."""
    return w.place(w.robot.radius_m + cm / 100.0, 2.0, math.pi)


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
    r = w.robot.radius_m
    face_x = x - r * math.cos(math.radians(15))
    expect = face_x / math.cos(math.radians(15))
    assert s.range_left_m == pytest.approx(expect, abs=1e-9) and s.range_right_m == pytest.approx(expect, abs=1e-9)


def test_off_axis_mount_measures_from_the_sensor_face():
    cfg = load_config("static")
    cfg = replace(cfg, maze=replace(cfg.maze, density=0.0))
    w = World(cfg, robot=robot_with(40.0, 0.0, 10.0))
    w.reset(0)
    x = 1.0
    s = w.place(x, 2.0, math.pi)  # facing the left wall, beams parallel to the heading
    face = w.robot.radius_m - 0.01
    expect = x - face * math.cos(math.radians(40))
    assert s.range_left_m == pytest.approx(expect, abs=1e-9) and s.range_right_m == pytest.approx(expect, abs=1e-9)


def _empty_world(**sensors):
    cfg = load_config("static")
    w = World(replace(cfg, maze=replace(cfg.maze, density=0.0)),
              robot=replace(DEFAULT, sensors=replace(DEFAULT.sensors, **sensors)))
    w.reset(0)
    return w


def test_a_cone_sees_a_wall_the_ray_misses():
    """Driving along the bottom wall 60 cm from it: the right ray (-15 deg) would meet it 2.2 m
    ahead, beyond the 1.5 m cast; a 30 deg cone's outer ray (-30 deg) meets it at 1.15 m."""
    ray, cone = _empty_world(), _empty_world(beam="cone", cone_deg=30.0, cone_rays=5)
    r = ray.robot.radius_m
    face_y = 0.6 - r * math.sin(math.radians(15))
    s_ray, s_cone = ray.place(1.0, 0.6, 0.0), cone.place(1.0, 0.6, 0.0)
    assert face_y / math.sin(math.radians(15)) > ray.cfg.sensor.max_range_m
    assert s_ray.range_right_m == ray.cfg.sensor.max_range_m  # nothing in reach
    assert s_cone.range_right_m == pytest.approx(face_y / math.sin(math.radians(30)), abs=1e-9)
    assert s_cone.adc_right > s_ray.adc_right  # 1.15 m still reads above the floor voltage


def test_a_one_ray_cone_is_the_ray():
    ray, one = _empty_world(), _empty_world(beam="cone", cone_deg=30.0, cone_rays=1)
    rng = __import__("random").Random(5)
    for _ in range(50):
        x, y, th = rng.uniform(0.3, 3.7), rng.uniform(0.3, 3.7), rng.uniform(-math.pi, math.pi)
        assert ray.place(x, y, th)[:8] == one.place(x, y, th)[:8]  # codes, bearing, flags, mm, ranges
