"""The board's wheel trim (bvq.pipeline.trim): its integer rule, its place in the tick, and what it
learns in the simulator on a robot whose motors are not twins."""

import pytest

from bvq.pipeline import tick as tk
from bvq.pipeline import trim as wt

P = wt.TrimParams(count_shift=0, duty_shift=0)


def test_the_trim_slows_one_wheel_and_rounds_half_up():
    w = wt.Trim()
    assert w.apply(200, -37) == (200, -37)
    w.t = 154  # left 15 % slower
    assert w.apply(200, 200) == ((200 * 870 + 512) >> 10, 200) == (170, 200)
    w.t = -154
    assert w.apply(200, 200) == (200, 170) and w.apply(-200, -200) == (-200, -170)  # >> rounds down


def _windows(w, n, per_l, per_r, duty=200, ticks=10, learn=True):
    """``n`` windows driving ``duty`` (scaled by the trim) on wheels moving ``per_l``/``per_r``
    counts per unit of duty each tick."""
    cl = cr = 0
    w.start(0, 0)
    for _ in range(n):
        for _ in range(ticks):
            left, right = w.apply(duty, duty)
            w.drove(left, right)
            cl, cr = cl + round(left * per_l), cr + round(right * per_r)
        w.close(P, cl & 0xFFFF, cr & 0xFFFF, learn)


def test_the_trim_walks_to_equal_speeds_and_stays_within_a_step():
    w = wt.Trim()
    _windows(w, 400, 0.3, 0.25)  # the left wheel 20 % faster per duty
    ideal = 1024 * (1 - 0.25 / 0.3)  # 170.7
    assert abs(w.t - ideal) <= 2 * P.step + 1
    seen = set()
    for _ in range(20):
        _windows(w, 1, 0.3, 0.25)
        seen.add(w.t)
    assert max(seen) - min(seen) <= 2 * P.step + 1
    m = wt.Trim()
    _windows(m, 400, 0.25, 0.3)  # the mirror: the right wheel faster, the right one slowed
    assert abs(m.t + ideal) <= 2 * P.step + 1


def test_windows_that_tell_nothing_leave_the_trim_alone():
    w = wt.Trim(t=7)
    _windows(w, 30, 0.3, 0.25, duty=-150)  # reversing
    _windows(w, 30, 0.3, 0.25, learn=False)  # paused
    assert w.t == 7 and (w.cl, w.cr, w.ul, w.ur) == (0, 0, 0, 0)
    _windows(w, 30, 0.0, 0.25)  # a wheel that did not turn
    assert w.t == 7


def test_the_trim_is_clamped_and_its_products_fit_int32():
    w = wt.Trim()
    _windows(w, 2000, 0.6, 0.1)  # a 6:1 motor: more than a trim should hide
    assert w.t == P.limit
    for t in (-P.limit, 0, P.limit):
        for sums in ((65535, 0, 0, 65535), (0, 65535, 65535, 0), (65535,) * 4):
            lr, rl = (sums[0] * sums[3]) >> 12, (sums[1] * sums[2]) >> 12
            e = lr * (1024 - max(t, 0)) - rl * (1024 - max(-t, 0))
            assert -2**31 <= e < 2**31
            assert -P.limit <= wt.step(P, t, *sums) <= P.limit
    assert wt._leak(65535, 4095, P.leak) == 65535  # a full sum stays in uint16


def test_params_fit_the_robot_and_refuse_what_would_overflow():
    from bvq.errors import BvqError
    from bvq.robot import DEFAULT
    from bvq.robot.profile import trim_params

    p = trim_params(DEFAULT, 255, 10)
    assert p == wt.TrimParams(0, 0)  # 1,019 counts and 2,550 duty a window at most: no shift
    assert wt.params(10, 1000, 68.0).duty_shift == 2  # the Blue Pill's 10,000 duty a window
    with pytest.raises(BvqError, match="int16"):
        wt.params(40, 1000, 68.0)


def test_the_online_tick_holds_the_trim_when_paused_and_reset_zeroes_it():
    from bvq.pipeline import learner as fx

    lp = fx.params(2, 2)
    on = tk.Online.start(lp, [[0, 0], [0, 0]], P)
    on.trim.t, on.trim.cl = 40, 900
    on.command(tk.PAUSE)
    on.trim.start(0, 0)
    on.trim.drove(100, 100)
    on.drive(True, (500, 100), (100, 100), False)  # would step the trim, were it learning
    assert on.trim.t == 40
    assert on.drive(False, (0, 0), (100, 100), True) == (0, 0)  # stopped: the motors get nothing
    on.command(tk.RESET)
    assert (on.trim.t, on.trim.cl) == (0, 0)


def _learn(reality, episodes):
    from bvq.boards import target_of
    from bvq.learn.online import adapt
    from bvq.pipeline.defaults import resolve_policy
    from bvq.pipeline.policy import load
    from bvq.robot import DEFAULT
    from bvq.sim.config import apply_overrides, load_config
    from bvq.sim.world import World

    pol = load(resolve_policy(None))
    cfg = apply_overrides(load_config("static"), {"reality": reality}) if reality else load_config("static")
    world = World(cfg, pipeline=pol.pipeline(target_of(DEFAULT.board.name)), robot=DEFAULT)
    return pol, adapt(pol, world, episodes, seed=0, lp_kw={"table": False})[0]


def test_a_robot_with_a_weak_motor_learns_its_trim_and_evaluation_drives_with_it():
    from bvq.controllers.qbv import QBV

    pol, learned = _learn({"motor_gain_left": 0.85}, 4)
    t = learned.training["online"]["trim"]["t"]
    assert -170 <= t <= -135  # the right wheel slowed ~15 %: 1024 * 0.15 = 154
    from bvq.pipeline.quantize import quantize
    from bvq.pipeline.reference import argmax

    # table = 0: the live table is the exported int8 one, untouched, and decides as it does
    assert learned.training["online"]["updates"] == 0
    assert [argmax(r) for r in learned.q] == [argmax(r) for r in quantize(pol.q).q8]
    ctrl = QBV.from_policy(learned)
    assert ctrl.trim.t == t and QBV.from_policy(pol).trim is None
    _, nominal = _learn(None, 4)
    assert abs(nominal.training["online"]["trim"]["t"]) <= 30
