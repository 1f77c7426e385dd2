"""Float Q-table -> int8, one scale and offset per state (row).

The robot only ever takes the argmax of a row, and the argmax is unchanged by subtracting a
row's maximum and multiplying by a positive number. So each row is stored as its *advantage*
over the best action, stretched to the full int8 range::

    q8[s][a] = round_half_away((Q[s][a] - max_a Q[s]) * scale[s]),  scale[s] = 127 / (max - min)

(scale 1 for a flat row). Values lie in -127..0, the best action is exactly 0, and two actions
tie only when their float gap is under half a step of that row's own spread. A single global
scale loses this: trained rows sit far from 0 and differ by hundredths, so most collapse to
ties. ``Q ~= q8 / scale[s] + offset[s]`` restores the values (the per-row numbers are recorded
in the generated header). We report every state whose argmax changes, except where the float
row was itself tied at the top.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from bvq.pipeline.actions import round_half_away
from bvq.pipeline.reference import argmax

RULE = "q8 = round((q - rowmax) * 127 / (rowmax - rowmin))"  #: halves away from 0; -127..0


@dataclass(frozen=True)
class Quantized:
    q8: tuple[tuple[int, ...], ...]
    scales: tuple[float, ...]  #: per state: int8 steps per unit of Q
    offsets: tuple[float, ...]  #: per state: the row maximum that was subtracted
    changed: tuple[int, ...]  #: states whose greedy action differs (float ties excluded)
    float_ties: tuple[int, ...]  #: states whose float row ties at the top

    rule = RULE

    @property
    def agreement(self) -> float:
        return 1.0 - len(self.changed) / len(self.q8)


def quantize(q: Sequence[Sequence[float]]) -> Quantized:
    rows, scales, offsets, changed, ties = [], [], [], [], []
    for s, row in enumerate(q):
        row = [float(v) for v in row]
        top = max(row)
        row8, scale = quantize_row(row)
        rows.append(row8)
        scales.append(scale)
        offsets.append(float(top))
        if sum(1 for v in row if v == top) > 1:
            ties.append(s)
        elif argmax(row) != argmax(row8):
            changed.append(s)
    return Quantized(tuple(rows), tuple(scales), tuple(offsets), tuple(changed), tuple(ties))


def quantize_row(row: Sequence[float]) -> tuple[tuple[int, ...], float]:
    """One row's int8 values and scale, for any finite floats.

    A row whose spread or scale a float cannot hold (values near +-1e308, or subnormal ones)
    is first multiplied by a power of two, which is exact, so it keeps its argmax too; its
    recorded scale may then be ``inf``.

    >>> quantize_row([1e308, -1e308, 0.0])[0], quantize_row([5e-324, 0.0, -5e-324])[0]
    ((0, -127, -64), (0, -64, -127))
    """
    top, low = max(row), min(row)
    scale, e = (127.0 / (top - low) if top > low else 1.0), 0
    if not 0.0 < scale < math.inf:
        e = math.frexp(max(abs(top), abs(low)))[1]
        row = [math.ldexp(v, -e) for v in row]
        top = max(row)
        scale = 127.0 / (top - min(row))
    row8 = tuple(max(-127, min(0, round_half_away((v - top) * scale))) for v in row)
    try:
        return row8, math.ldexp(scale, -e)
    except OverflowError:
        return row8, math.inf
