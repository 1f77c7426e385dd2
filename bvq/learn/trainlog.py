"""The per-episode training log as CSV (one header line, one row per episode, no wall clock)."""

from __future__ import annotations

import io
from typing import Iterable, Sequence

from bvq.learn.qlearn import LOG_FIELDS


def to_csv(rows: Iterable[Sequence]) -> str:
    out = io.StringIO()
    out.write(",".join(LOG_FIELDS) + "\n")
    for row in rows:
        out.write(",".join(repr(v) if isinstance(v, float) else str(v) for v in row) + "\n")
    return out.getvalue()



def from_csv(text: str) -> list[tuple]:
    """Rows of :func:`to_csv` back as tuples (ints stay ints, floats floats)."""
    lines = text.splitlines()
    if not lines or lines[0] != ",".join(LOG_FIELDS):
        raise ValueError("not a bvq training log (header differs)")
    return [tuple(float(v) if any(c in v for c in ".en") else int(v) for v in ln.split(",")) for ln in lines[1:]]
