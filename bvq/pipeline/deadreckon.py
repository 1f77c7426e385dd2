"""Fixed-point dead reckoning: the default bearing source on the robot, and its reference.

The firmware has no compass by default, so it integrates its own wheel commands: each tick the
heading (uint16 binary angle, 65536 = 360 deg, counter-clockwise positive) turns by
``(duty_right - duty_left) * gain_q8 >> 8``. The bearing to the goal is ``goal - heading``.
``heading_step`` has a line-for-line twin, ``bvq_heading_step()``, in the generated C.
"""

from __future__ import annotations

import math

from bvq.pipeline.actions import round_half_away
from bvq.pipeline.targets import TICK_HZ, Target

VMAX_MM_S = 300  #: full-duty wheel speed (the paper's 0.3 m/s)
TRACK_MM = 150  #: default wheel separation; set at export with ``--track-mm``


def gain_q8(target: Target, vmax_mm_s: int = VMAX_MM_S, track_mm: int = TRACK_MM) -> int:
    """Binary-angle units per tick per duty count of wheel difference, Q8 fixed point.

    dtheta [rad] = (v_r - v_l) / track * dt, v = duty / pwm_max * vmax.
    """
    rad_per_count = vmax_mm_s / target.pwm_max / track_mm / TICK_HZ
    return round_half_away(rad_per_count * 65536 / (2 * math.pi) * 256)


def heading_step(gain: int, heading: int, duty_left: int, duty_right: int) -> int:
    """Heading after one tick of the given signed duties (unsigned 16-bit wrap, floor shift)."""
    turn = ((duty_right - duty_left) * gain) >> 8
    return (heading + turn) & 0xFFFF


def bearing_to_goal(goal: int, heading: int) -> int:
    """Relative bearing of the goal direction, as the controller's bearing input."""
    return (goal - heading) & 0xFFFF
