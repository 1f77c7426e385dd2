"""The board's Sharp floor: each sensor's output with nothing in range, learned from its own
readings, and the ADC offset that maps the unit back onto the curve the LUT was built for;
defined once in integer Python (its C twin, ``bvq_floor_*`` in the generated firmware, must
match it bit for bit).

Why: a GP2Y0A21's curve sits up to about ±0.15 V off the typical one (the datasheet's
unit-to-unit spread), and the LUT assumes the typical unit. With nothing in range a unit reads
its floor (``V_FLOOR``, 0.30 V typical) plus its own offset; no object can read lower. So the
lowest reading a sensor gives, over a while of driving, is its floor, and ``floor - nominal``
its offset, in ADC codes. This undoes an *offset* only: a unit whose curve differs in gain, not
level, is left as it is.

**Estimate** per sensor ``f`` (ADC code), from ``start`` at boot (the floor of a unit 0.30 V
high: twice the spread, so every unit's floor is below it). Every tick, on a reading ``adc``
that is not at a rail (the guard's wiring fault, :func:`bvq.pipeline.tick.at_rail`)::

    if adc <= f:   f = max(adc, low);  c = 0          a reading at or under the floor: the floor
    else:          c = c + 1; if c == rise: f = min(f + 1, start); c = 0

so ``f`` falls at once to the lowest reading and rises a code only after ``rise`` ticks (82 s
at 50 Hz) without one as low: a glitch does not stay. ``low`` is the floor of a unit 0.30 V
low, kept off the rail.

**Correction**: the code every later stage (the LUT, the memory stage) reads, this tick's
estimate applied::

    code = clamp(adc - (f - nominal), 0, adc_max)

The rail guard reads the raw codes. Until a sensor has once seen open space its ``f`` is at most
``start``, so the board may read the world up to 0.30 V too far for the first seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

from bvq.pipeline.sharp import V_FLOOR
from bvq.pipeline.targets import Target

SPAN_V = 0.30  #: the estimate starts this far above the typical floor and stays within it below
RISE = 4096  #: ticks above the estimate before it rises one code


@dataclass(frozen=True)
class FloorParams:
    nominal: int  #: the typical unit's floor, in codes (what the LUT assumes)
    start: int  #: the estimate at boot, and its ceiling
    low: int  #: the lowest it may go
    adc_max: int
    rail: int  #: codes within this of a rail are a wiring fault, not a reading
    rise: int = RISE


def params(target: Target, rail: int) -> FloorParams:
    """The floor's codes on ``target``'s ADC (``rail``: :data:`bvq.pipeline.tick.RAIL_SHIFT`'s margin)."""
    nominal = target.adc_code(V_FLOOR)
    start = min(target.adc_code(V_FLOOR + SPAN_V), target.adc_max - rail - 1)
    low = max(target.adc_code(max(0.0, V_FLOOR - SPAN_V)), rail + 1)
    return FloorParams(nominal, start, low, target.adc_max, rail)


@dataclass
class Floor:
    """Both sensors' estimates and their tick counts (left, right)."""

    f: list[int]
    c: list[int]

    @classmethod
    def boot(cls, p: FloorParams) -> "Floor":
        return cls([p.start, p.start], [0, 0])

    def see(self, p: FloorParams, side: int, adc: int) -> None:
        """One tick's reading of one sensor (the module docstring's rule)."""
        if adc <= p.rail or adc >= p.adc_max - p.rail:
            return
        if adc <= self.f[side]:
            self.f[side], self.c[side] = max(adc, p.low), 0
            return
        self.c[side] += 1
        if self.c[side] == p.rise:
            self.f[side], self.c[side] = min(self.f[side] + 1, p.start), 0

    def fix(self, p: FloorParams, side: int, adc: int) -> int:
        """The code the later stages read for this raw one."""
        v = adc - (self.f[side] - p.nominal)
        return 0 if v < 0 else p.adc_max if v > p.adc_max else v
