"""ADC counts -> distance (mm) lookup table, built per target from the Sharp far branch.

65 uint16 entries indexed by the ADC's top 6 bits, linearly interpolated on the low bits in
integer arithmetic (see :func:`bvq.pipeline.reference.adc_to_mm`): 130 bytes of flash instead
of 2-8 kB for a full table, and no float on the microcontroller.
"""

from __future__ import annotations

from bvq.pipeline import sharp
from bvq.pipeline.actions import round_half_away
from bvq.pipeline.targets import Target

INDEX_BITS = 6
MAX_MM = 800  #: the sensor's rated range; farther readings report this
MIN_MM = int(sharp.PEAK_CM * 10)  #: the fold-back peak: the nearest distance the LUT can say


def lut_shift(target: Target) -> int:
    return target.adc_bits - INDEX_BITS


def build_lut(target: Target, curve: sharp.Curve | None = None) -> tuple[int, ...]:
    """Distance in mm at ADC codes ``k << shift`` for k = 0..64 (the last one just past full
    scale), on the typical unit's far branch or on ``curve``, a calibrated unit's."""
    far_branch_distance = sharp.far_branch_distance if curve is None else curve.far_branch_distance
    shift = lut_shift(target)
    out = []
    for k in range((1 << INDEX_BITS) + 1):
        volts = (k << shift) * target.vref_mv / (1 << target.adc_bits) / 1000.0
        mm = far_branch_distance(volts) * 10.0
        out.append(min(MAX_MM, max(MIN_MM, round_half_away(mm) if mm != float("inf") else MAX_MM)))
    assert all(a >= b for a, b in zip(out, out[1:])), "LUT must not rise with ADC counts"
    return tuple(out)
