"""A row of ``bvq verify``'s summary: one check, how much it covered, what it found."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Sequence


@dataclass
class Row:
    check: str
    target: str
    vectors: int = 0
    mismatches: int = 0
    status: str = "ok"  #: ok | FAIL | skipped
    note: str = ""
    extra: dict = field(default_factory=dict)


def skipped(check: str, target: str, need: Iterable[str]) -> Row:
    return Row(check, target, status="skipped", note="not installed: " + ", ".join(need))


def table(rows: Sequence[Row]) -> str:
    head = ("check", "pipeline", "vectors", "mismatches", "status")
    body = [(r.check, r.target, f"{r.vectors:,}", f"{r.mismatches:,}", r.status) for r in rows]
    w = [max(len(x[i]) for x in [head, *body]) for i in range(5)]
    line = lambda cells: "  ".join(c.ljust(w[i]) if i < 2 or i == 4 else c.rjust(w[i]) for i, c in enumerate(cells))
    out = [line(head), line(tuple("-" * x for x in w))] + [line(b) for b in body]
    notes = [f"  {r.check} [{r.target}]: {r.note}" for r in rows if r.note]
    return "\n".join(out + ([""] + notes if notes else []))
