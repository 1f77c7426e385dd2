"""World: determinism, contacts, movers, sensing through the pipeline."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from bvq.boards import target_of
from bvq.errors import BvqError
from bvq.pipeline import reference
from bvq.pipeline.spec import build_pipeline
from bvq.robot import DEFAULT
from bvq.sim import World, load_config


def _empty(cfg=None, **top):
    cfg = cfg or load_config("static")
    return replace(cfg, maze=replace(cfg.maze, density=0.0), **top)


def _run(cfg, seed, steps=1500, layout_seed=None):
    w = World(cfg)
    w.reset(seed, layout_seed)
    out = []
    for i in range(steps):
        t = w.step(0.8, 0.5 if (i // 100) % 2 else 0.8)
        s = w.sense()
        out.append((w.pose, s, t, w.movers))
    return repr(out).encode(), w


@pytest.mark.parametrize("scenario", ["static", "dynamic", "noisy"])
def test_same_seed_same_trajectory_bytes(scenario):
    cfg = load_config(scenario)
    a, wa = _run(cfg, 7)
    b, wb = _run(cfg, 7)
    assert a == b
    assert (wa.collisions, wa.impact_speeds, wa.path_length) == (wb.collisions, wb.impact_speeds, wb.path_length)
    c, _ = _run(cfg, 8)
    assert a != c


def test_history_does_not_leak_between_episodes():
    cfg = load_config("dynamic")
    w = World(cfg)
    w.reset(1)
    for _ in range(300):
        w.step(1.0, 0.2)
    w.reset(4)
    trace = [(w.step(0.8, 0.8), w.pose) for _ in range(500)]
    fresh = World(cfg)
    fresh.reset(4)
    assert trace == [(fresh.step(0.8, 0.8), fresh.pose) for _ in range(500)]


def test_layout_seed_fixes_layout_seed_varies_start():
    w = World(load_config("static"))
    w.reset(1, layout_seed=5)
    rects, pose = w.layout.rects, w.pose
    w.reset(2, layout_seed=5)
    assert w.layout.rects == rects and w.pose != pose
    w.reset(5)
    assert w.layout.rects == rects


@pytest.mark.parametrize("contact", ["slide", "stick"])
def test_driving_into_a_wall_counts_one_event_and_goes_on(contact):
    w = World(_empty(contact=contact))
    w.reset(3)
    w.body.angle = w._th = math.pi  # face the left wall
    w._ctrl.angle = math.pi
    for _ in range(400):
        t = w.step(1.0, 1.0)
    assert w.collisions == 1
    assert len(w.impact_speeds) == 1 and 0.2 < w.impact_speeds[0] <= 0.3 + 1e-9
    assert t.contact and w.sense().flags & reference.FLAG_CONTACT
    x, _, _ = w.pose
    assert x == pytest.approx(w.robot.radius_m, abs=0.003)  # held by the wall, no tunnelling
    for _ in range(100):  # back off: contact ends, episode still running
        t = w.step(-1.0, -1.0)
    assert not t.contact and w.steps == 500


def test_slide_glides_and_stick_stops_on_an_oblique_hit():
    ys = {}
    for contact in ("slide", "stick"):
        w = World(_empty(contact=contact))
        w.reset(3)
        w.body.angle = w._th = w._ctrl.angle = 0.8 * math.pi
        y0 = None
        for _ in range(300):
            t = w.step(1.0, 1.0)
            if t.contact and y0 is None:
                y0 = w.pose[1]
        ys[contact] = w.pose[1] - y0
    assert ys["slide"] > 0.3 and abs(ys["stick"]) < 0.05


def test_dynamic_discs_move_at_speed_and_stay_in_the_arena():
    cfg = load_config("dynamic")
    w = World(cfg)
    w.reset(11)
    assert len(w.movers) == 3
    start = [(x, y) for x, y, *_ in w.movers]
    size = w.layout.size
    for _ in range(3000):
        w.step(0.0, 0.0)
        for x, y, vx, vy, r in w.movers:
            assert r == pytest.approx(0.075)
            assert -0.01 < x - r and x + r < size[0] + 0.01 and -0.01 < y - r and y + r < size[1] + 0.01
            assert math.hypot(vx, vy) == pytest.approx(0.2, rel=0.05)
    assert w.mover_bounces > 0  # 60 s of motion includes elastic bounces
    end = [(x, y) for x, y, *_ in w.movers]
    assert all(math.dist(a, b) > 0.05 for a, b in zip(start, end))


def test_noise_off_readings_are_exact_pipeline_codes():
    from bvq.pipeline import sharp

    w = World(load_config("static"))
    w.reset(2)
    p = w.pipeline
    for i in range(400):
        w.step(0.8, 0.6)
        s = w.sense()
        for code, rng, mm in ((s.adc_left, s.range_left_m, s.mm_left), (s.adc_right, s.range_right_m, s.mm_right)):
            v = sharp.V_FLOOR if rng >= w.cfg.sensor.max_range_m else sharp.voltage(rng * 100.0)
            assert code == p.target.adc_code(v)
            assert mm == reference.adc_to_mm(p, code)


def test_sensors_hold_between_updates_at_the_datasheet_period():
    w = World(load_config("static"))
    w.reset(0)
    samples = 0
    n = 5000
    for _ in range(n):
        before = w._next_l
        w.step(0.3, -0.3)
        samples += w._next_l != before
    period = n * w.cfg.dt_s / samples
    assert period == pytest.approx(0.0383, rel=0.03)


def _on(board: str):
    """The shipped robot on another board."""
    return replace(DEFAULT, board=replace(DEFAULT.board, name=board))


def test_pipeline_must_be_for_the_robots_board():
    with pytest.raises(BvqError, match="not the robot's board's"):
        World(load_config("static"), build_pipeline(target=target_of("stm32f103")))
    w = World(load_config("static"), build_pipeline(target=target_of("stm32f103")), robot=_on("stm32f103"))
    s = w.reset(0)
    assert 0 <= s.adc_left <= 4095 and w.pipeline.target.adc_max == 4095 and w.mm_table[s.adc_left] == s.mm_left
    # the Uno has the Mega's ADC and PWM: one pipeline serves both
    World(load_config("static"), build_pipeline(target=target_of("arduino-mega")), robot=_on("arduino-uno"))


def test_wheel_views_follow_the_body():
    w = World(_empty())
    w.reset(3)
    assert w.wheel_omega == (0.0, 0.0) and w.wheel_duty == (0.0, 0.0)
    for _ in range(100):
        w.step(0.8, 0.8)
    om_l, om_r = w.wheel_omega
    assert w.wheel_duty == (0.8, 0.8)
    assert om_l == pytest.approx(0.8 * 0.3 / 0.06, rel=1e-3) and om_r == pytest.approx(om_l, rel=1e-6)
    w.body.angle = w._th = w._ctrl.angle = math.pi  # now push the left wall
    for _ in range(400):
        w.step(1.0, 1.0)
    assert max(map(abs, w.wheel_omega)) < 0.05 and w.wheel_speeds[0] == pytest.approx(0.3)


@pytest.mark.parametrize("scenario", ["static", "dynamic", "noisy"])
def test_cffi_fast_path_is_byte_identical_to_the_public_api(scenario):
    cfg = load_config(scenario)
    traces = []
    for fast in (True, False):
        w = World(cfg, fast=fast)
        w.reset(3)
        traces.append(repr([(w.step(0.8, 0.5 if (i // 90) % 2 else 0.8), w.pose, w.sense(), w.movers) for i in range(2000)]))
    assert traces[0] == traces[1]


def test_inlined_adc_equals_target_adc_code():
    import random

    from bvq.pipeline import sharp

    for target in ("arduino-mega", "stm32f103"):
        w = World(load_config("static"), robot=_on(target))
        w.reset(0)
        t = w.pipeline.target
        rnd = random.Random(1)
        for _ in range(20000):
            cm = rnd.uniform(0.0, 200.0)
            v = sharp.voltage(cm)
            code = int(v * 1000.0 * w._sharps.adc_pow / w._sharps.adc_vref)
            code = 0 if code < 0 else min(code, w._sharps.adc_max)
            assert code == t.adc_code(v)


def test_no_tunnelling_under_random_driving_and_crowding_movers():
    import random

    cfg = load_config("dynamic")
    cfg = replace(cfg, dynamic=replace(cfg.dynamic, count=8))
    w = World(cfg)
    rnd = random.Random(0)
    r = w.robot.radius_m
    for ep in range(4):
        w.reset(ep)
        W, H = w.layout.size
        for i in range(1000):
            if i % 25 == 0:
                cmd = rnd.uniform(-1, 1), rnd.uniform(-1, 1)
            w.step(*cmd)
            x, y, _ = w.pose
            assert r - 0.006 < x < W - r + 0.006 and r - 0.006 < y < H - r + 0.006
            for x0, y0, x1, y1 in w.layout.rects:
                assert math.hypot(max(x0 - x, 0, x - x1), max(y0 - y, 0, y - y1)) > r - 0.006
            for mx, my, *_ in w.movers:
                assert 0.07 < mx < W - 0.07 and 0.07 < my < H - 0.07


def test_trajectory_recording_is_optional_and_matches_pose():
    w = World(load_config("static"), record=True)
    w.reset(0)
    poses = []
    for _ in range(50):
        w.step(0.8, 0.7)
        poses.append(w.pose[:2])
    assert len(w.trajectory) == 51 and [t[:2] for t in w.trajectory[1:]] == poses
    quiet = World(load_config("static"))
    quiet.reset(0)
    quiet.step(0.8, 0.7)
    assert quiet.trajectory == []


def test_a_slow_robot_gets_the_same_travel_not_the_same_time():
    from bvq.sim.config import apply_overrides

    def robot(v):
        return replace(DEFAULT, drive=replace(DEFAULT.drive, max_speed_mps=v))

    cfg = load_config("static")
    assert World(cfg, robot=robot(0.3)).max_steps == 2000 == World(cfg, robot=robot(0.5)).max_steps
    assert World(cfg, robot=robot(0.15)).max_steps == 4000
    assert World(cfg, robot=robot(0.2)).max_steps == 3000
    flat = apply_overrides(cfg, {"cap_speed_mps": 0.0})
    assert World(flat, robot=robot(0.15)).max_steps == 2000
