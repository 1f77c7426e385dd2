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

**Estimate** per sensor ``f`` (uint8, in units of ``2**unit_shift`` codes, ``unit_shift =
max(0, adc_bits - 10)``: a 10-bit code), from ``start`` at boot (the floor of a unit 0.30 V
high: twice the spread, so every unit's floor is below it). Every tick, on a raw reading
``adc`` that is not at a rail (the guard's wiring fault, :func:`bvq.pipeline.tick.at_rail`),
unless learning is paused, with ``a = adc >> unit_shift``::

    if a <= f:             f = max(a, low);  c = 0         at or under the floor: the floor
    elif a decision tick:  c = (c + 1) & 255; if c == 0: f = min(f + 1, start)

so ``f`` falls at once to the lowest reading and rises one unit only after 256 decision windows
(51 s at the shipped 5 a second) without one as low: a glitch does not stay. ``c`` is a uint8.
``low`` is the floor of a unit 0.30 V low, kept off the rail.

**Correction**: the code every later stage (the LUT, the memory stage) reads, this tick's
estimate applied::

    code = clamp(adc - ((f - nominal) << unit_shift), 0, adc_max)

The rail guard reads the raw codes. Until a sensor has once seen open space its ``f`` is at most
``start``, so the board may read the world up to 0.30 V too far for the first seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

from bvq.errors import BvqError
from bvq.pipeline.sharp import V_FLOOR
from bvq.pipeline.targets import Target

SPAN_V = 0.30  #: the estimate starts this far above the typical floor and stays within it below


@dataclass(frozen=True)
class FloorParams:
    nominal: int  #: the typical unit's floor (what the LUT assumes), in units
    start: int  #: the estimate at boot, and its ceiling, in units
    low: int  #: the lowest it may go, in units
    unit_shift: int  #: a unit is 2**unit_shift codes (a 10-bit code)
    adc_max: int
    rail: int  #: codes within this of a rail are a wiring fault, not a reading


def params(target: Target, rail: int) -> FloorParams:
    """The floor's units on ``target``'s ADC (``rail``: the guard's margin in codes)."""
    us = max(0, target.adc_bits - 10)
    nominal = target.adc_code(V_FLOOR) >> us
    start = min(target.adc_code(V_FLOOR + SPAN_V), target.adc_max - rail - 1) >> us
    low = max(target.adc_code(max(0.0, V_FLOOR - SPAN_V)), rail + 1) >> us
    if start > 255:
        raise BvqError(f"Sharp floor: {target.name}'s ADC puts 0.6 V at unit {start}, over a uint8")
    return FloorParams(nominal, start, low, us, target.adc_max, rail)


@dataclass
class Floor:
    """Both sensors' estimates and their window counts (left, right)."""

    f: list[int]
    c: list[int]

    @classmethod
    def boot(cls, p: FloorParams) -> "Floor":
        return cls([p.start, p.start], [0, 0])

    def see(self, p: FloorParams, side: int, adc: int, deciding: bool) -> None:
        """One tick's raw reading of one sensor (the module docstring's rule)."""
        if adc <= p.rail or adc >= p.adc_max - p.rail:
            return
        a = adc >> p.unit_shift
        if a <= self.f[side]:
            self.f[side], self.c[side] = max(a, p.low), 0
        elif deciding:
            self.c[side] = (self.c[side] + 1) & 0xFF
            if self.c[side] == 0:
                self.f[side] = min(self.f[side] + 1, p.start)

    def fix(self, p: FloorParams, side: int, adc: int) -> int:
        """The code the later stages read for this raw one."""
        v = adc - ((self.f[side] - p.nominal) << p.unit_shift)
        return 0 if v < 0 else p.adc_max if v > p.adc_max else v


def learned(online: dict) -> tuple[FloorParams, Floor] | None:
    """The floors a learned policy file records (``training.online.floor``), or None."""
    rec = online.get("floor")
    return None if not rec else (FloorParams(**rec["params"]), Floor(list(rec["f"]), [0, 0]))
