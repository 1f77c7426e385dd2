"""The board's fixed-point odometry, trig and arrival rule (``bvq.pipeline``), against floats.

The C twins are checked against these by ``bvq verify`` (tests/verify/test_verify.py); here the
Python reference itself is held to what a robot needs: a metre driven reads a metre, a turn in
place comes back to its heading, the counters may wrap, and the stated error bounds hold.
"""

import math
from dataclasses import replace

import pytest

from bvq.pipeline import odometry, trig
from bvq.pipeline.odometry import NO_D2, Odometry, encoder_params, open_loop_params
from bvq.robot import DEFAULT as ROBOT
from bvq.robot.profile import Bumper, OdometryCal, odo_params

BAM = 65536 / (2 * math.pi)


def _counts(mm: float) -> int:
    mm_per_count = 2 * math.pi * ROBOT.drive.wheel_radius_mm / ROBOT.encoders.counts_per_rev
    return round(mm / mm_per_count)


def _drive(odo: Odometry, left_mm: float, right_mm: float, ticks: int) -> None:
    """Both wheels' counters moving steadily to ``left_mm``/``right_mm`` over ``ticks`` ticks."""
    for t in range(1, ticks + 1):
        odo.sense(_counts(left_mm * t / ticks) & 0xFFFF, _counts(right_mm * t / ticks) & 0xFFFF)


def _fresh() -> Odometry:
    o = Odometry(odo_params(ROBOT, 255))
    o.reset()
    o.set_goal(3000, 0)
    return o


def test_a_metre_straight_reads_a_metre():
    o = _fresh()
    _drive(o, 1000.0, 1000.0, 200)  # 5 mm per tick: 0.25 m/s
    x, y, th = o.pose_mm
    assert abs(x - 1000) <= 1 and y == 0 and th == 0


def test_a_turn_in_place_comes_back_to_its_heading():
    o = _fresh()
    arc = math.pi * ROBOT.drive.wheelbase_mm  # one revolution: each wheel travels pi * wheelbase
    _drive(o, -arc, arc, 400)
    x, y, th = o.pose_mm
    err = min(th, 65536 - th)
    assert err <= 0.01 * 65536 and abs(x) <= 1 and abs(y) <= 1  # within 1 % of a turn, on the spot


def test_a_quarter_arc_ends_where_the_geometry_says():
    """Left wheel still, right wheel drives: a pivot about the left wheel by 90 deg."""
    o = _fresh()
    wb = ROBOT.drive.wheelbase_mm
    _drive(o, 0.0, math.pi / 2 * wb, 300)
    x, y, th = o.pose_mm
    assert abs(th - 16384) <= 40  # 0.2 deg
    # the centre moves on a circle of radius wb/2 about the left wheel: (wb/2, wb/2)
    assert abs(x - wb / 2) <= 2 and abs(y - wb / 2) <= 2


def test_counters_may_wrap():
    a, b = _fresh(), _fresh()
    for o, start in ((a, 0), (b, 65000)):
        o.reset(start, start)
        for t in range(1, 300):
            c = (start + 30 * t) & 0xFFFF
            o.sense(c, c)
    assert a.pose_mm == b.pose_mm and a.pose_mm[0] > 2000


def test_a_glitch_is_clamped_to_dmax():
    o = _fresh()
    o.sense(30000, 30000)  # a wire glitch: 30000 counts in one tick
    lim = o.p.dmax
    ref = _fresh()
    ref.sense(lim, lim)
    assert o.pose_mm == ref.pose_mm


def test_open_loop_integrates_the_duties():
    p = open_loop_params(255, 150.0, 0.3, 50, 200)
    o = Odometry(p)
    o.set_goal(3000, 0)
    for _ in range(50):  # one second at full duty: 0.3 m
        o.sense(255, 255)
    assert abs(o.pose_mm[0] - 300) <= 1


def test_arrival_within_stop_radius_and_at_closest_approach():
    o = _fresh()
    o.set_goal(1000, 150)  # passes 150 mm to the side: inside the 200 mm zone, outside the 50 mm stop
    arrived_at = None
    for t in range(1, 400):
        c = _counts(5.0 * t)
        _, arrived = o.sense(c, c)
        if arrived and arrived_at is None:
            arrived_at = o.pose_mm[0]
    assert arrived_at is not None and abs(arrived_at - 1000) <= 10  # the closest approach
    assert o.arrived  # sticky
    o.set_goal(3000, 0)
    assert not o.arrived and o.last_d2 == NO_D2


def test_passing_outside_the_zone_never_arrives():
    o = _fresh()
    o.set_goal(1000, 300)
    for t in range(1, 400):
        c = _counts(5.0 * t)
        o.sense(c, c)
    assert not o.arrived


def test_the_bearing_points_at_the_goal():
    o = _fresh()
    o.set_goal(0, 1000)  # straight to the left
    b, _ = o.look()
    assert abs(b - 16384) <= 4


def test_atan2_error_bound_and_exact_axes():
    worst = 0.0
    for dy in range(-32767, 32768, 97):
        for dx in range(-32767, 32768, 389):
            got = trig.atan2_bam(dy, dx)
            want = math.atan2(dy, dx) * BAM
            err = abs((got - want + 32768) % 65536 - 32768)
            worst = max(worst, err)
    assert worst <= 4.0  # docs/firmware.md states the bound measured over the whole range: 3.86
    assert [trig.atan2_bam(*v) for v in ((0, 1), (1, 0), (0, -1), (-1, 0), (0, 0))] == [0, 16384, 32768, 49152, 0]


def test_sin_q14_error_bound():
    worst = max(abs(trig.sin_q14(a) - 16384 * math.sin(a / BAM)) for a in range(65536))
    assert worst <= 2.5  # 2.37 of 16384 (1.4e-4): linear interpolation between 65 entries, floored
    assert trig.sin_q14(0) == 0 and trig.sin_q14(16384) == 16384 and trig.sin_q14(49152) == -16384


def test_constants_that_would_overflow_are_refused():
    with pytest.raises(ValueError, match="16383"):
        odometry.params(0.25, 150, 20000, 50, 200, False)
    with pytest.raises(ValueError, match="does not fit"):
        odometry.params(200.0, 150, 100, 50, 200, False)  # 200 mm per count: d leaves int16


def test_encoder_params_of_the_shipped_robot():
    p = encoder_params(60.0, 1493.88, 150.0, 0.3, 50, 200)
    assert p.k_d <= 32767 and p.k_t <= 32767 and not p.open_loop
    assert p == odo_params(ROBOT, 255)


def _calibrated(left_mm: float, right_mm: float, track_mm: float):
    """The shipped robot with its odometry calibrated to these wheels (the profile's [odometry])."""
    return replace(ROBOT, odometry=OdometryCal(left_mm, right_mm, track_mm))


def test_equal_calibrated_wheels_give_the_uncalibrated_constants():
    p = odo_params(_calibrated(60.0, 60.0, 150.0), 255)
    assert p == odo_params(ROBOT, 255) and not p.per_wheel


def test_each_wheel_moves_by_its_own_radius():
    """A right wheel 2 % larger: equal counts on both wheels drive a left curve whose radius the
    geometry gives (the track's 152 mm), and the distance is the mean of the two wheels'."""
    robot = _calibrated(60.0, 61.2, 152.0)
    p = odo_params(robot, 255)
    assert p.per_wheel and p.k_dr > p.k_d and p.k_tr > p.k_t
    o = Odometry(p)
    o.reset()
    o.set_goal(3000, 0)
    _drive(o, 1000.0, 1000.0, 200)  # counts of 1 m on the nominal wheel
    sl, sr = 1000.0, 1000.0 * 61.2 / 60.0
    th = (sr - sl) / 152.0
    r = (sl + sr) / 2 / th
    x, y, bam = o.pose_mm
    assert abs(bam - th * BAM) <= 3
    assert abs(x - r * math.sin(th)) <= 2 and abs(y - r * (1 - math.cos(th))) <= 2


def test_open_loop_wheels_scale_with_their_calibrated_radius():
    robot = _calibrated(60.0, 63.0, 0.0)
    blind = replace(robot, encoders=replace(robot.encoders, kind="none"))
    p, q = odo_params(blind, 255), open_loop_params(255, 150.0, 0.3, 50, 200)
    assert p.k_d == q.k_d and p.k_t == q.k_t and abs(p.k_dr / p.k_d - 1.05) < 1e-3


def _bumped(share: float | None) -> Odometry:
    robot = ROBOT if share is None else replace(ROBOT, bumper=Bumper(fitted=True, odometry_share=share))
    o = Odometry(odo_params(robot, 255))
    o.reset()
    return o


def _drive_held(odo: Odometry, left_mm: float, right_mm: float, ticks: int, held: bool) -> None:
    for t in range(1, ticks + 1):
        odo.step(_counts(left_mm * t / ticks) & 0xFFFF, _counts(right_mm * t / ticks) & 0xFFFF, held)


def test_a_pressed_bumper_keeps_its_share_of_the_distance_and_all_of_the_turn():
    """0.25 of a metre driven with the bumper pressed; a whole turn in place pressed is a whole turn."""
    o = _bumped(0.25)
    assert o.p.held_q8 == 64
    _drive_held(o, 1000.0, 1000.0, 200, True)
    assert abs(o.pose_mm[0] - 250) <= 2 and o.pose_mm[1] == 0
    o = _bumped(0.25)
    arc = math.pi * ROBOT.drive.wheelbase_mm
    _drive_held(o, -arc, arc, 400, True)
    th = o.pose_mm[2]
    assert min(th, 65536 - th) <= 0.01 * 65536


def test_a_pressed_bumper_changes_nothing_without_one_fitted_or_unpressed():
    ref, unfitted, unpressed = _bumped(None), _bumped(None), _bumped(0.5)
    _drive_held(ref, 700.0, 900.0, 150, False)
    _drive_held(unfitted, 700.0, 900.0, 150, True)  # the flag set, but the profile has no bumper
    _drive_held(unpressed, 700.0, 900.0, 150, False)
    assert ref.p.held_q8 == 256 and not ref.p.holds
    assert (ref.x, ref.y, ref.th) == (unfitted.x, unfitted.y, unfitted.th) == (unpressed.x, unpressed.y, unpressed.th)


def test_a_held_step_floors_a_reverse_distance_as_the_c_shift_does():
    p = _bumped(0.5).p
    for n in range(1, 40):  # a reverse step straight back whose distance is odd: floor, not toward 0
        d = (-2 * n * p.k_d + (1 << (p.s_d - 1))) >> p.s_d
        if d % 2:
            break
    o = _bumped(0.5)
    o.step(-n, -n, True)
    assert d % 2 and o.th == 0 and o.x == ((d * 128 >> 8) * 16384 + 8192) >> 14 == (d - 1) // 2
