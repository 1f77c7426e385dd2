"""The per-episode training log as CSV (one header line, one row per episode, no wall clock)."""

from __future__ import annotations

import io
import typing
from typing import Iterable, Sequence

from bvq.learn.qlearn import LOG_FIELDS, EpisodeLog

#: each column's type, from the record's annotations (a float column is written with repr)
_TYPES = tuple(typing.get_type_hints(EpisodeLog).values())


def to_csv(rows: Iterable[Sequence]) -> str:
    out = io.StringIO()
    out.write(",".join(LOG_FIELDS) + "\n")
    for row in rows:
        out.write(",".join(repr(v) if isinstance(v, float) else str(v) for v in row) + "\n")
    return out.getvalue()


def from_csv(text: str) -> list[EpisodeLog]:
    """Rows of :func:`to_csv` back as records; ValueError if it is not such a log."""
    lines = text.splitlines()
    if not lines or lines[0] != ",".join(LOG_FIELDS):
        raise ValueError("not a bvq training log (header differs)")
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        values = line.split(",")
        if len(values) != len(_TYPES):
            raise ValueError(f"line {n} has {len(values)} fields, not {len(_TYPES)}")
        rows.append(EpisodeLog(*(kind(v) for kind, v in zip(_TYPES, values))))
    return rows
