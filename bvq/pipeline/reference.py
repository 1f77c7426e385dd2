"""The C-equivalent reference of the decision pipeline: pure integer Python.

Every function here has a line-for-line twin in ``firmware_templates/bvq_policy.h.j2``; the
verifier runs both over the input domain and demands identical outputs. Keep them integer:
no float, no Python-only rounding, unsigned 16-bit wrap where C wraps.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

from bvq.pipeline.spec import Pipeline

FLAG_CONTACT = 1  #: flags bit 0: bumper pressed or wheel stalled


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


def duty(p: Pipeline, action: int, mm_left: int, mm_right: int) -> tuple[int, int]:
    """Signed PWM duty (left, right) of an action, after the optional crossed BV reflex."""
    left, right = p.duties[action]
    if p.reflex_gain_q8:
        prox_l = max(0, p.reflex_range_mm - mm_left)
        prox_r = max(0, p.reflex_range_mm - mm_right)
        left = _clamp(left - ((p.reflex_gain_q8 * prox_r) >> 8), p.target.pwm_max)
        right = _clamp(right - ((p.reflex_gain_q8 * prox_l) >> 8), p.target.pwm_max)
    return left, right


def _clamp(x: int, limit: int) -> int:
    return -limit if x < -limit else limit if x > limit else x


def decide(p: Pipeline, q: Sequence[Sequence], adc_left: int, adc_right: int, bearing: int, flags: int = 0) -> Decision:
    """The whole pipeline for one tick: what ``bvq_decide()`` computes on the robot."""
    mm_l = adc_to_mm(p, adc_left)
    mm_r = adc_to_mm(p, adc_right)
    state = encode(p, mm_l, mm_r, bearing, flags)
    action = argmax(q[state])
    d_l, d_r = duty(p, action, mm_l, mm_r)
    return Decision(mm_l, mm_r, state, action, d_l, d_r)
