"""The C-equivalent reference of the decision pipeline: pure integer Python.

Every function here has a line-for-line twin in ``firmware_templates/bvq_policy.h.j2``; the
verifier runs both over the input domain and demands identical outputs. Keep them integer:
no float, no Python-only rounding, unsigned 16-bit wrap where C wraps.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

from bvq.pipeline.spec import GOAL_G_MAX, GOAL_G_SHIFT, GOAL_W_SHIFT, Pipeline

FLAG_CONTACT = 1  #: flags bit 0: bumper pressed or wheel stalled
FLAG_BLOCKED = 2  #: flags bit 1: the memory stage's "the goal's side read near a moment ago"


class Decision(NamedTuple):
    mm_left: int
    mm_right: int
    state: int
    action: int
    duty_left: int
    duty_right: int


def adc_to_mm(p: Pipeline, adc: int) -> int:
    """LUT lookup on the top bits, linear interpolation on the low bits (all unsigned 16-bit)."""
    i = adc >> p.lut_shift
    frac = adc & ((1 << p.lut_shift) - 1)
    hi, lo = p.lut[i], p.lut[i + 1]
    return hi - (((hi - lo) * frac) >> p.lut_shift)


def distance_bin(edges: Sequence[int], mm: int) -> int:
    """Number of edges at or below ``mm``: bin k holds edges[k-1] <= mm < edges[k]."""
    b = 0
    for e in edges:
        if mm >= e:
            b += 1
    return b


def bearing_bin(sectors: int, bearing: int) -> int:
    """Sector of a uint16 binary angle (65536 = 360 deg), sectors centred on 0 deg."""
    bits = sectors.bit_length() - 1
    return ((bearing + (1 << (15 - bits))) & 0xFFFF) >> (16 - bits)


def encode(p: Pipeline, mm_left: int, mm_right: int, bearing: int, flags: int) -> int:
    """Mixed-radix state index, first feature most significant."""
    state = 0
    for f in p.encoder.features:
        if f.kind == "dmin":
            digit = distance_bin(f.edges, min(mm_left, mm_right))
        elif f.kind == "dleft":
            digit = distance_bin(f.edges, mm_left)
        elif f.kind == "dright":
            digit = distance_bin(f.edges, mm_right)
        elif f.kind == "bearing":
            digit = bearing_bin(f.sectors, bearing)
        elif f.kind == "contact":
            digit = flags & FLAG_CONTACT
        elif f.kind == "memory":
            digit = (flags & FLAG_BLOCKED) >> 1
        else:  # side
            digit = 1 if mm_right < mm_left else 0
        state = state * f.size + digit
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
    mm_r = adc_to_mm(p, adc_right)
    state = encode(p, mm_l, mm_r, bearing, flags)
    action = argmax(q[state])
    d_l, d_r = duty(p, action, mm_l, mm_r, bearing)
    return Decision(mm_l, mm_r, state, action, d_l, d_r)
