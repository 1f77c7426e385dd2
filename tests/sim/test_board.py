"""The simulated board (``bvq.sim.board``): encoder counts from the wheels, slip, scale errors,
and a world whose bearing and arrival are the board's own (``bearing = "odometry"``)."""

from __future__ import annotations

import math
from dataclasses import replace

from bvq.robot import DEFAULT as ROBOT
from bvq.robot.profile import Bumper
from bvq.sim import World, load_config


def _empty(**top):
    cfg = load_config("static")
    return replace(cfg, maze=replace(cfg.maze, density=0.0), **top)


def _mm_per_count() -> float:
    return 2 * math.pi * ROBOT.drive.wheel_radius_mm / ROBOT.encoders.counts_per_rev


def test_counts_follow_the_rim_travel_on_a_free_floor():
    w = World(_empty())
    w.reset(0)
    x0, y0, _ = w.pose
    for _ in range(100):
        w.step(0.5, 0.5)
    x1, y1, _ = w.pose
    travelled_mm = math.hypot(x1 - x0, y1 - y0) * 1000
    for c in (w.board.count_l, w.board.count_r):
        assert abs(c * _mm_per_count() - travelled_mm) <= 0.02 * travelled_mm
    assert w.odometry_error_m < 0.005  # no slip, no scale error: the estimate stays on the robot


def test_pushing_a_wall_slips_the_wheels_and_the_odometry_runs_on():
    w = World(_empty())
    w.reset(0)
    width, height = w.layout.size
    r = ROBOT.radius_m
    w.place(width - r - 0.002, height / 2, 0.0)  # nose against the east wall
    c0 = w.board.count_l
    x0 = w.pose[0]
    for _ in range(100):
        w.step(1.0, 1.0)
    moved_mm = (w.pose[0] - x0) * 1000
    counted_mm = ((w.board.count_l - c0) & 0xFFFF) * _mm_per_count()
    assert abs(moved_mm) < 5 and counted_mm > 400  # ~0.3 m/s for 2 s of spinning wheels


def _push_estimate_mm(robot) -> float:
    """How far the board's estimate moves while the robot pushes the east wall for 2 s."""
    w = World(_empty(), robot=robot)
    w.reset(0)
    width, height = w.layout.size
    w.place(width - robot.radius_m - 0.002, height / 2, 0.0)
    x0 = w.board.odo.x
    for _ in range(100):
        w.step(1.0, 1.0)
    return (w.board.odo.x - x0) / 256


def test_a_fitted_bumper_holds_the_estimate_while_the_body_is_held():
    """The simulator presses the bumper on contact; the board then keeps the profile's share of
    each step's distance: 0 stands still against the wall, a quarter runs on a quarter as far."""
    free = _push_estimate_mm(ROBOT)
    held = [_push_estimate_mm(replace(ROBOT, bumper=Bumper(fitted=True, odometry_share=s))) for s in (0.0, 0.25)]
    assert free > 400 and abs(held[0]) < 15 and abs(held[1] - free / 4) < 15, (free, held)


def _reversal(kind: str, k: int | None = None) -> tuple[int, int, int]:
    """Full duty forward for 1 s, then full reverse for 1 s: the left counter after the forward
    second, its peak, and where it ends (``k``: the single channel's lag instead of the profile's)."""
    robot = replace(ROBOT, encoders=replace(ROBOT.encoders, kind=kind))
    w = World(_empty(), robot=robot)
    w.reset(0)
    if k is not None:
        w.board.wheel.k = k
    for _ in range(50):
        w.step(1.0, 1.0)
    forward = peak = w.board.count_l
    for _ in range(50):
        w.step(-1.0, -1.0)
        peak = max(peak, w.board.count_l)
    return forward, peak, w.board.count_l - (1 << 16 if w.board.count_l >= 1 << 15 else 0)


def test_a_single_channel_counts_by_the_boards_speed_estimate_not_the_duty_sign():
    """The wheels roll on forward for the motor's lag after the reversal. A quadrature counter
    follows the rim; a single channel counts as the firmware does, by the board's lag estimate
    (bvq.pipeline.wheel_dir), and ends within a few counts of it. With the lag gone (K = 255:
    the duty's sign, the firmware's rule until 2026-12-24) it counts the roll-on backwards and
    ends twice the roll-on lower."""
    q_fwd, q_peak, q_end = _reversal("quadrature")
    s_fwd, _, s_end = _reversal("single")
    _, _, sign_end = _reversal("single", k=255)
    roll_on = q_peak - q_fwd
    assert q_fwd == s_fwd > 0 and roll_on > 20  # the wheel's lag (motor_tau_s) carries it on
    assert abs(s_end - q_end) <= 0.1 * roll_on
    assert abs(sign_end - (q_end - 2 * roll_on)) <= 0.1 * roll_on


def test_a_wheel_scale_error_bends_the_estimate():
    errs = []
    for scale in (0.0, 0.03):
        cfg = _empty()
        w = World(replace(cfg, reality=replace(cfg.reality, wheel_scale_left=scale)))
        w.reset(0)
        for _ in range(250):
            w.step(0.6, 0.6)
        errs.append(w.odometry_error_m)
    assert errs[0] < 0.005 and errs[1] > 0.03


def test_true_and_odometry_bearing_agree_at_the_start():
    w = World(load_config("static"))
    s = w.reset(3)
    diff = (s.bearing - w.true_bearing() + 32768) % 65536 - 32768
    assert abs(diff) <= 200  # the goal rounded to whole mm and atan2's 4 units: well under 1.1 deg


def _steer_to_goal(w: World) -> None:
    """Drive episode 1 towards the goal by the controller's bearing until the world says it ended."""
    s = w.reset(1)
    for _ in range(w.cfg.max_steps):
        b = (s.bearing + 32768) % 65536 - 32768
        turn = max(-0.3, min(0.3, b / 16384))
        t = w.step(0.6 - turn, 0.6 + turn)
        s = w.sense()
        if t.reached:
            break


def test_believing_it_arrived_far_from_the_goal_is_a_failure():
    """Wheels 40 % smaller than the profile says: the board counts 1/0.6 of the distance driven and
    stops well short of the goal, believing it is there. The arrival is the board's; the verdict
    is the truth's."""
    cfg = _empty()
    w = World(replace(cfg, reality=replace(cfg.reality, wheel_scale_left=-0.4, wheel_scale_right=-0.4)))
    _steer_to_goal(w)
    assert w.reached and not w.success
    gx, gy = w.goal
    assert math.hypot(w.pose[0] - gx, w.pose[1] - gy) > ROBOT.goal.radius_mm / 1000


def test_with_the_true_bearing_the_same_drive_succeeds():
    cfg = _empty(bearing="true")
    w = World(replace(cfg, reality=replace(cfg.reality, wheel_scale_left=-0.4, wheel_scale_right=-0.4)))
    _steer_to_goal(w)
    assert w.reached and w.success
