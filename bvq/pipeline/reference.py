"""The C-equivalent reference of the decision pipeline: pure integer Python.

Every function here has a line-for-line twin in the C core's stage files
(``firmware_templates/stages/``, composed by ``bvq_policy.c.j2``); the verifier runs both over
the input domain and demands identical outputs. Keep them integer: no float, no Python-only
rounding, unsigned 16-bit wrap where C wraps.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

# the flags and bins are the feature registry's; named here too for the reference's readers
from bvq.pipeline.features import FLAG_BLOCKED, FLAG_CONTACT, KINDS, SCALAR, bearing_bin, distance_bin
from bvq.pipeline.spec import GOAL_G_MAX, GOAL_G_SHIFT, GOAL_W_SHIFT, Pipeline

__all__ = ["FLAG_BLOCKED", "FLAG_CONTACT", "bearing_bin", "distance_bin"]


class Decision(NamedTuple):
    mm_left: int
    mm_right: int
    state: int
    action: int
    duty_left: int
    duty_right: int


def adc_to_mm(p: Pipeline, adc: int, right: bool = False) -> int:
    """LUT lookup on the top bits, linear interpolation on the low bits (all unsigned 16-bit),
    in the left sensor's LUT or (``right``) the right one's."""
    lut = p.luts[1] if right else p.lut
    i = adc >> p.lut_shift
    frac = adc & ((1 << p.lut_shift) - 1)
    hi, lo = lut[i], lut[i + 1]
    return hi - (((hi - lo) * frac) >> p.lut_shift)


def encode(p: Pipeline, mm_left: int, mm_right: int, bearing: int, flags: int) -> int:
    """Mixed-radix state index, first feature most significant; each digit is its kind's
    (:data:`bvq.pipeline.features.KINDS`)."""
    state = 0
    for f in p.encoder.features:
        kind = KINDS[f.kind]
        state = state * f.size + kind.digit(f, kind.source(SCALAR, mm_left, mm_right, bearing, flags))
    return state


def argmax(row: Sequence) -> int:
    """Index of the largest entry; ties go to the lowest index (the C loop uses ``>``)."""
    best = 0
    for i in range(1, len(row)):
        if row[i] > row[best]:
            best = i
    return best


def cut(p: Pipeline, mm: int) -> int:
    """The reflex's cut of the *other* wheel's duty for one sensor's distance: gain x proximity."""
    prox = p.reflex_range_mm - mm if mm < p.reflex_range_mm else 0
    return (p.reflex_gain_q8 * prox) >> 8


def goal_turn(p: Pipeline, action: int, mm_left: int, mm_right: int, bearing: int) -> int:
    """The classical BV's goal bias of an action in duty counts, + turns left:
    ``(((w * g) >> 8) * k) >> s`` with ``w = min(mm_l, mm_r, range) >> 2`` (it fades near
    obstacles), ``g = min(|b|, 16384) >> 7``
    for the bearing ``b`` as a signed angle (90 deg or more: full), negated for a goal on the
    right (b < 0; 180 deg, -32768, is on the right)."""
    k = p.goal_q[action] if p.goal_q else 0
    if not k:
        return 0
    near = mm_left if mm_left < mm_right else mm_right
    w = (near if near < p.reflex_range_mm else p.reflex_range_mm) >> GOAL_W_SHIFT
    sb = bearing - 65536 if bearing >= 32768 else bearing
    g = (GOAL_G_MAX if abs(sb) > GOAL_G_MAX else abs(sb)) >> GOAL_G_SHIFT
    turn = (((w * g) >> 8) * k) >> p.goal_shift
    return -turn if sb < 0 else turn


def duty(p: Pipeline, action: int, mm_left: int, mm_right: int, bearing: int = 0) -> tuple[int, int]:
    """Signed PWM duty (left, right) of an action: its duties less the goal bias's turn, less the
    crossed reflex's cuts (the right sensor slows the left wheel), each clamped once."""
    left, right = p.duties[action]
    if p.reflex_gain_q8:
        turn = goal_turn(p, action, mm_left, mm_right, bearing)
        left = _clamp(left - turn - cut(p, mm_right), p.target.pwm_max)
        right = _clamp(right + turn - cut(p, mm_left), p.target.pwm_max)
    return left, right


def _clamp(x: int, limit: int) -> int:
    return -limit if x < -limit else limit if x > limit else x


def decide(p: Pipeline, q: Sequence[Sequence], adc_left: int, adc_right: int, bearing: int, flags: int = 0) -> Decision:
    """The whole pipeline for one tick: what ``bvq_decide()`` computes on the robot."""
    mm_l = adc_to_mm(p, adc_left)
    mm_r = adc_to_mm(p, adc_right, True)
    state = encode(p, mm_l, mm_r, bearing, flags)
    action = argmax(q[state])
    d_l, d_r = duty(p, action, mm_l, mm_r, bearing)
    return Decision(mm_l, mm_r, state, action, d_l, d_r)
