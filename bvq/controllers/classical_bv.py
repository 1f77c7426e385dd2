"""Classical Braitenberg vehicle: crossed inhibitory wiring plus a goal-seeking bias, fixed gains.

It reads the same two distances as the Q-BV (``Sensing.mm_left`` / ``mm_right``: simulated
Sharp voltage -> ADC -> the pipeline's LUT) and the same uint16 goal bearing, so the two are
compared on equal sensing. Each tick::

    p_L = clamp((R - mm_left) / R, 0, 1)          proximity, 0 beyond R, 1 at contact
    p_R = clamp((R - mm_right) / R, 0, 1)
    g   = clamp(bearing / 90 deg, -1, 1)           goal to the left is positive
    w   = 1 - max(p_L, p_R)                        the goal bias fades near obstacles
    left  = BASE - K_INH * p_R - K_GOAL * w * g    crossed: the right sensor inhibits the left
    right = BASE - K_INH * p_L + K_GOAL * w * g    wheel, and the left sensor the right wheel

An obstacle on the left slows the right wheel, so the vehicle turns right, away from it
(Braitenberg's vehicle 3b, "explorer"). The gains are fixed constants, tuned once by grid
search on *training* layouts 0..39 (never on the evaluation range): 78 gain sets, ranked by
success rate, then by collisions per episode. A first guess (k_inh 1.0, k_goal 0.3, range
400 mm) reached 100% there with 1.6 contacts per episode; the chosen gains 0.58 (see
``docs/training.md``). ``experiments/bv_gains.py`` reruns such a search (54 sets, other
training layouts), and these gains rank first there too. The baseline is made as strong as we
could, not left weak.
"""

from __future__ import annotations

from dataclasses import dataclass

from bvq.controllers.base import Controller
from bvq.pipeline.actions import BV_BASE, BV_GOAL, BV_INH, BV_RANGE_MM


@dataclass(frozen=True)
class BVGains:
    """Defaults: the tuned gains, kept in :mod:`bvq.pipeline.actions` (the ``gate`` actions are
    their integer twin)."""

    base: float = BV_BASE  #: forward PWM fraction with nothing in range (the paper's "forward")
    k_inh: float = BV_INH  #: crossed inhibition at full proximity (PWM fraction)
    k_goal: float = BV_GOAL  #: goal-seeking turn at 90 deg or more off the goal (PWM fraction)
    range_mm: int = BV_RANGE_MM  #: proximity starts below this distance


class ClassicalBV(Controller):
    name = "classical BV"
    knows = "two IR ranges + goal bearing"

    def __init__(self, gains: BVGains = BVGains()):
        self.gains = gains
        self._r = float(gains.range_mm)

    def act(self, world, sensing) -> tuple[float, float]:
        g = self.gains
        r = self._r
        p_l = min(1.0, max(0.0, (r - sensing.mm_left) / r))
        p_r = min(1.0, max(0.0, (r - sensing.mm_right) / r))
        b = sensing.bearing
        if b >= 32768:
            b -= 65536
        goal = min(1.0, max(-1.0, b / 16384.0))  # 16384 = 90 deg
        w = 1.0 - max(p_l, p_r)
        turn = g.k_goal * w * goal
        left = g.base - g.k_inh * p_r - turn
        right = g.base - g.k_inh * p_l + turn
        return min(1.0, max(-1.0, left)), min(1.0, max(-1.0, right))

    def memory_bytes(self) -> int:
        # four fixed gains as int16 fixed point, two proximities and the bearing term
        return 4 * 2 + 3 * 2
