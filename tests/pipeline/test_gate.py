"""The memory gate's integer parts: the classical BV's goal bias as a pipeline action, the
memory stage, and the decision hold, against their float and hand-worked expectations."""

import random

import pytest

from bvq.boards import DEFAULT_BOARD, target_of
from bvq.controllers.classical_bv import ClassicalBV
from bvq.errors import BvqError
from bvq.pipeline import reference as ref
from bvq.pipeline import tick as tk
from bvq.pipeline.actions import BV_REFLEX
from bvq.pipeline.spec import build_pipeline
from bvq.sim.world import Sensing

T = target_of(DEFAULT_BOARD)
GATE = build_pipeline("wide-memory", "gate", BV_REFLEX, target=T, decision_ticks=10)
FAR = 800  # beyond the reflex's 600 mm: no cut, full goal bias


def test_a_goal_bias_needs_a_reflex():
    with pytest.raises(BvqError, match="give it a reflex"):
        build_pipeline("wide", "gate", None, target=T)


@pytest.mark.parametrize("bearing, sign", [(0, 0), (16384, 1), (49152, -1), (32768, -1), (20000, 1), (60000, -1), (65535, 0)])
def test_goal_turn_turns_towards_the_goal(bearing, sign):
    turn = ref.goal_turn(GATE, 0, FAR, FAR, bearing)
    full = round(0.1 * T.pwm_max)
    if sign == 0:
        assert turn == 0
    else:
        assert turn * sign > 0 and abs(turn) <= full
    if bearing in (16384, 49152, 32768, 20000):  # 90 deg or more off: the full bias
        assert abs(turn) in (full - 1, full)
    assert ref.goal_turn(GATE, 1, FAR, FAR, bearing) == 0  # the gate's second action has none


def test_goal_turn_fades_near_obstacles_and_towards_the_nose():
    assert ref.goal_turn(GATE, 0, 0, FAR, 16384) == 0  # touching: no goal bias
    half = ref.goal_turn(GATE, 0, 300, FAR, 16384)
    assert abs(half - ref.goal_turn(GATE, 0, FAR, FAR, 16384) / 2) <= 1
    assert abs(ref.goal_turn(GATE, 0, FAR, FAR, 8192) - ref.goal_turn(GATE, 0, FAR, FAR, 16384) / 2) <= 1


def test_the_gate_bv_is_the_classical_bv_in_integers():
    """The ``bv`` action's duties are the float BV's to within 2.5 duty counts of 255: each
    floor (the reflex's, the goal bias's two 8 x 8 products) truncates (2.42 at worst over
    200,000 random inputs)."""
    bv = ClassicalBV()
    rng = random.Random(0)
    for _ in range(5000):
        mm_l, mm_r, b = rng.randint(70, 800), rng.randint(70, 800), rng.randint(0, 65535)
        s = Sensing(0, 0, b, 0, mm_l, mm_r, 0.0, 0.0, False)
        want = bv.act(None, s)
        got = ref.duty(GATE, 0, mm_l, mm_r, b)
        assert abs(got[0] - want[0] * T.pwm_max) <= 2.5 and abs(got[1] - want[1] * T.pwm_max) <= 2.5, (mm_l, mm_r, b)


def test_the_left_sensor_slows_the_right_wheel():
    left, right = ref.duty(GATE, 1, 200, FAR, 0)
    assert right < left == GATE.duties[1][0]


def _code(mm):
    """An ADC code that reads ``mm`` or nearer (the LUT falls as the code rises)."""
    return next(c for c in range(T.adc_max + 1) if ref.adc_to_mm(GATE, c) <= mm)


def test_memory_holds_a_near_reading_for_its_hold_and_flags_the_goal_side():
    m = tk.Memory()
    near, far = _code(300), _code(2000) if ref.adc_to_mm(GATE, 0) >= 2000 else 0
    assert tk.memory_update(GATE, m, near, far, 8000) == ref.FLAG_BLOCKED  # goal left, left near
    assert (m.left, m.right) == (50, 0)
    assert tk.memory_update(GATE, m, far, far, 60000) == 0  # goal right: the left memory does not count
    assert m.left == 49
    for _ in range(48):
        tk.memory_update(GATE, m, far, far, 8000)
    assert m.left == 1 and tk.memory_flag(GATE, m, 8000) == ref.FLAG_BLOCKED
    assert tk.memory_update(GATE, m, far, far, 8000) == 0 and m.left == 0  # 50 ticks: forgotten
    m.left = m.right = 5
    assert tk.memory_flag(GATE, m, 0) == 0 and tk.memory_flag(GATE, m, 32768) == 0  # ahead, behind: neither


def test_the_board_holds_a_decision_for_its_period():
    """The table's choice at tick 0, 10, 20 ...; in between the held action, its duty following
    the distances and the bearing."""
    q = [[0.0, 1.0] if s % 2 else [1.0, 0.0] for s in range(GATE.n_states)]  # gate off when blocked
    h = tk.Hold()
    actions = []
    for t in range(25):
        flags = ref.FLAG_BLOCKED if 3 <= t < 15 else 0
        d = tk.hold(GATE, h, ref.decide(GATE, q, _code(FAR), _code(FAR), 16384, flags), 16384)
        actions.append(d.action)
    assert actions == [0] * 10 + [1] * 10 + [0] * 5
