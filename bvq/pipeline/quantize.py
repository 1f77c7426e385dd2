"""Float Q-table -> int8 with one symmetric scale.

``scale = 127 / max|Q|`` (1 for an all-zero table); each value is ``round_half_away(Q * scale)``
clipped to [-127, 127] (-128 is never used, so negation is safe). Only the greedy action
matters on the robot, so we report every state whose argmax changes, except where the float
row was itself tied at the top (the int8 row then ties too, or picks one of the tied actions).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from bvq.pipeline.actions import round_half_away
from bvq.pipeline.reference import argmax


@dataclass(frozen=True)
class Quantized:
    q8: tuple[tuple[int, ...], ...]
    scale: float
    changed: tuple[int, ...]  #: states whose greedy action differs (float ties excluded)
    float_ties: tuple[int, ...]  #: states whose float row ties at the top

    @property
    def agreement(self) -> float:
        return 1.0 - len(self.changed) / len(self.q8)


def quantize(q: Sequence[Sequence[float]]) -> Quantized:
    peak = max((abs(v) for row in q for v in row), default=0.0)
    scale = 127.0 / peak if peak > 0 else 1.0
    q8 = tuple(tuple(max(-127, min(127, round_half_away(v * scale))) for v in row) for row in q)
    changed, ties = [], []
    for s, (row, row8) in enumerate(zip(q, q8)):
        top = max(row)
        if sum(1 for v in row if v == top) > 1:
            ties.append(s)
        elif argmax(row) != argmax(row8):
            changed.append(s)
    return Quantized(q8, scale, tuple(changed), tuple(ties))
