"""Which way a wheel turns, for a single-channel encoder (``encoders.kind = "single"``). Integer only.

Channel A's edges carry no direction, so the board counts each one up or down by its estimate of
the wheel's speed: the motor's first-order lag (the profile's ``drive.motor_tau_s``, the
simulator's motor model) driven by the PWM of every tick, in quarters of it::

    e    = (pwm >> 2) - w
    w   += (e * k + (255 if e > 0 else 0)) >> 8        k = round(256 * (1 - exp(-tick / tau))), 1..255
    edge counts -1 while w < 0, else +1

``pwm`` is the duty the tick drove (0 while the motors are off: a fault, the arrival), ``>>``
floors, so the step rounds away from zero: ``w`` moves at least one unit towards the duty and
never past it, and settles on it exactly (a floor alone would leave it up to 5 units under a
small forward duty, counting a slowly turning wheel backwards). ``w`` starts at 0 on
``bvq_reset`` and stays within ``pwm >> 2``'s -64..63 (an 8-bit PWM), so the gap and its
product are one signed 8 x 8 multiply on an AVR. The sign of the duty alone (what the board
counted by until 2026-12-24) counts every edge of the wheel's roll-on after a reversal
backwards: twice the roll-on's distance wrong on every reversal the reflex makes.
``bvq_wheel_dir.h`` is the C twin (``bvq_settle`` steps it; the encoder interrupts count by it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from bvq.pipeline.targets import TICK_US

SHIFT = 8  #: k is in 1/256
#: the duties' quarters: an 8-bit PWM's -255..255 as -64..63, so a gap fits an int8
UNIT_SHIFT = 2
PWM_MAX = 255  #: the widest duty the stage takes (the boards with single-channel encoders)


def lag_k(motor_tau_s: float, tick_s: float = TICK_US / 1e6) -> int:
    """The lag's step per tick, in 1/256: what one tick of a first-order motor closes of its gap."""
    return max(1, min(255, round((1 << SHIFT) * (1.0 - math.exp(-tick_s / motor_tau_s)))))


def lag(k: int, w: int, pwm: int) -> int:
    """One tick of a wheel's speed estimate (quarter PWM units) towards the duty driven."""
    e = (pwm >> UNIT_SHIFT) - w
    return w + ((e * k + ((1 << SHIFT) - 1 if e > 0 else 0)) >> SHIFT)


@dataclass
class WheelDir:
    """Both wheels' speed estimates (quarter PWM units) and the direction each edge counts."""

    k: int
    w: list[int] = field(default_factory=lambda: [0, 0])

    def drive(self, pwm_l: int, pwm_r: int) -> tuple[int, int]:
        """After a tick's duties: the estimates step, and the direction (+-1) of the edges to come."""
        self.w = [lag(self.k, self.w[0], pwm_l), lag(self.k, self.w[1], pwm_r)]
        return self.dirs

    @property
    def dirs(self) -> tuple[int, int]:
        return (-1 if self.w[0] < 0 else 1, -1 if self.w[1] < 0 else 1)

    def reset(self) -> None:
        self.w = [0, 0]
