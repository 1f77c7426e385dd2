"""The registry of state feature kinds: each kind's size, its digit in Python and in C, in one place.

A feature reads one *input* of the decision (the nearer distance, one side's, the bearing, the
flags, which side is nearer) and turns it into a digit of the mixed-radix state. The integer
reference (:func:`bvq.pipeline.reference.encode`), the vectorised verifier
(:mod:`bvq.verify.expected`) and the C encoder (``firmware_templates/stages/bvq_encoders.h.j2``)
all read this table, so a new kind is one entry here and nothing else dispatches on its name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, NamedTuple, Sequence

FLAG_CONTACT = 1  #: flags bit 0: bumper pressed or wheel stalled
FLAG_BLOCKED = 2  #: flags bit 1: the memory stage's "the goal's side read near a moment ago"
FLAG_VALUES = 256  #: flags is a byte: every value a flag digit can read


class Ops(NamedTuple):
    """The two operations an input needs, so one source serves ints and numpy arrays alike."""

    min: Callable[[Any, Any], Any]
    less: Callable[[Any, Any], Any]  #: 1 where a < b, else 0, as an integer


SCALAR = Ops(min, lambda a, b: 1 if a < b else 0)


def distance_bin(edges: Sequence[int], mm: int) -> int:
    """Number of edges at or below ``mm``: bin k holds edges[k-1] <= mm < edges[k]."""
    b = 0
    for e in edges:
        if mm >= e:
            b += 1
    return b


def bearing_bin(sectors: int, bearing: int) -> int:
    """Sector of a uint16 binary angle (65536 = 360 deg), sectors centred on 0 deg."""
    bits = sectors.bit_length() - 1
    return ((bearing + (1 << (15 - bits))) & 0xFFFF) >> (16 - bits)


@dataclass(frozen=True)
class Kind:
    """One feature kind. ``source`` picks its input from (ops, mm_l, mm_r, bearing, flags);
    ``digit(f, x)`` is the digit of input ``x``; ``domain(f, mm_top)`` bounds the inputs, so a
    verifier can tabulate the digit once per input. ``c_source`` and ``c_digit`` are the same
    in C (``{x}`` the input, ``{k}`` the feature's index); ``c_bins`` names the per-feature C
    helper the digit calls, if any."""

    name: str
    short: str  #: its letter in a state label (``d2 b7``)
    size: Callable[[Any], int]
    source: Callable[[Ops, Any, Any, Any, Any], Any]
    digit: Callable[[Any, int], int]
    domain: Callable[[Any, int], int]
    c_source: str
    c_digit: str
    c_bins: str = ""  #: "distance" or "bearing": the helper bvq_encoders.h prints per feature
    reads: str = ""  #: the C parameter the source reads ("mm", "bearing" or "flags")

    @property
    def is_distance(self) -> bool:
        return self.c_bins == "distance"


def _distance(name: str, short: str, source, c_source: str) -> Kind:
    return Kind(name, short, lambda f: len(f.edges) + 1, source, lambda f, mm: distance_bin(f.edges, mm),
                lambda f, top: top, c_source, "bvq_dbin{k}({x})", c_bins="distance", reads="mm")


def _flag(name: str, short: str, digit, c_digit: str) -> Kind:
    return Kind(name, short, lambda f: 2, lambda o, l, r, b, fl: fl, lambda f, x: digit(x),
                lambda f, top: FLAG_VALUES, "flags", c_digit, reads="flags")


KINDS: dict[str, Kind] = {k.name: k for k in (
    _distance("dmin", "d", lambda o, l, r, b, fl: o.min(l, r), "mm_l < mm_r ? mm_l : mm_r"),
    _distance("dleft", "dl", lambda o, l, r, b, fl: l, "mm_l"),
    _distance("dright", "dr", lambda o, l, r, b, fl: r, "mm_r"),
    Kind("bearing", "b", lambda f: f.sectors, lambda o, l, r, b, fl: b, lambda f, b: bearing_bin(f.sectors, b),
         lambda f, top: 65536, "bearing", "bvq_bbin{k}({x})", c_bins="bearing", reads="bearing"),
    _flag("contact", "c", lambda x: x & FLAG_CONTACT, "({x} & BVQ_FLAG_CONTACT)"),
    # side: 1 when the right reading is nearer
    Kind("side", "s", lambda f: 2, lambda o, l, r, b, fl: o.less(r, l), lambda f, x: x, lambda f, top: 2,
         "mm_r < mm_l", "({x} ? 1u : 0u)", reads="mm"),
    _flag("memory", "m", lambda x: (x & FLAG_BLOCKED) >> 1, "(({x} & BVQ_FLAG_BLOCKED) >> 1)"),
)}


def c_digit(kind: str, k: int) -> str:
    """Feature ``k``'s digit as a C expression over ``bvq_encode``'s parameters."""
    kd = KINDS[kind]
    return kd.c_digit.format(k=k, x=kd.c_source)
