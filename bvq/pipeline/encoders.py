"""State encoders: how distances, bearing and flags become one state index (mixed radix).

An encoder is data (a list of features), so the Python reference and the generated C are
both produced from the same description. The first feature is the most significant digit.
"""

from __future__ import annotations

from dataclasses import dataclass

from bvq.errors import BvqError
from bvq.pipeline.features import KINDS

FEATURE_KINDS = tuple(KINDS)


@dataclass(frozen=True)
class Feature:
    """One digit of the state.

    kinds: ``dmin`` / ``dleft`` / ``dright`` bin a distance (mm) by ``edges``; ``bearing``
    splits the circle into ``sectors`` (a power of two) centred on 0; ``contact`` is flag bit 0
    (bumper or wheel stall); ``side`` is 1 when the right reading is nearer than the left;
    ``memory`` is flag bit 1, which the board's memory stage sets when the goal lies on a side
    that read nearer than ``near_mm`` within the last ``hold`` ticks
    (:func:`bvq.pipeline.tick.memory_update`: "the way to the goal was blocked a moment ago").
    """

    kind: str
    edges: tuple[int, ...] = ()
    sectors: int = 0
    near_mm: int = 0
    hold: int = 0

    @property
    def is_distance(self) -> bool:
        return KINDS[self.kind].is_distance

    @property
    def is_bearing(self) -> bool:
        return self.kind == "bearing"

    @property
    def size(self) -> int:
        return KINDS[self.kind].size(self)


@dataclass(frozen=True)
class Encoder:
    name: str
    features: tuple[Feature, ...]
    doc: str

    @property
    def reads_contact(self) -> bool:
        """Whether a state digit is the contact flag (bumper or stall), which the host can set."""
        return any(f.kind == "contact" for f in self.features)

    @property
    def n_states(self) -> int:
        n = 1
        for f in self.features:
            n *= f.size
        return n


_DIST_EDGES = (100, 200, 300, 400)  # 0-50 cm in 10 cm intervals, clamped to 0..4
_WIDE_EDGES = (150, 300, 450, 600)  # 0-60 cm in 15 cm intervals, clamped to 0..4

ENCODERS: dict[str, Encoder] = {
    e.name: e
    for e in (
        Encoder(
            "paper",
            (Feature("dmin", _DIST_EDGES), Feature("bearing", sectors=8)),
            "min(dL, dR) in 10 cm bins over 0-50 cm x 8 bearing sectors of 45 deg: 40 states",
        ),
        Encoder(
            "paper-contact",
            (Feature("contact"), Feature("dmin", _DIST_EDGES), Feature("bearing", sectors=8)),
            "the paper's 40 states plus a contact/stall bit: 80 states",
        ),
        Encoder(
            "side-contact",
            (
                Feature("contact"),
                Feature("side"),
                Feature("dmin", _DIST_EDGES),
                Feature("bearing", sectors=8),
            ),
            "contact bit, which side is nearer, min distance and bearing: 160 states",
        ),
        Encoder(
            "wide",
            (Feature("dmin", _WIDE_EDGES), Feature("bearing", sectors=8)),
            "min(dL, dR) in 15 cm bins over 0-60 cm (a 60 cm BV reflex's range) x 8 bearing "
            "sectors: 40 states",
        ),
        Encoder(
            "wide-memory",
            (Feature("dmin", _WIDE_EDGES), Feature("bearing", sectors=8), Feature("memory", near_mm=600, hold=50)),
            "the wide encoder plus a memory bit: the goal's side read under 60 cm (the reflex's "
            "range) within the last 50 ticks (1 s): 80 states",
        ),
        Encoder(
            "wide-contact",
            (Feature("contact"), Feature("dmin", _WIDE_EDGES), Feature("bearing", sectors=8)),
            "the wide encoder plus the contact/stall bit: 80 states",
        ),
    )
}


def validate(encoder: Encoder) -> None:
    """Reject encoders the C generator could not emit exactly."""
    for f in encoder.features:
        if f.kind not in FEATURE_KINDS:
            raise BvqError(f"encoder {encoder.name!r}: unknown feature kind {f.kind!r}")
        if f.is_bearing and (f.sectors < 2 or f.sectors > 256 or f.sectors & (f.sectors - 1)):
            raise BvqError(f"encoder {encoder.name!r}: bearing sectors must be a power of two 2..256")
        if f.kind == "memory" and not (0 < f.near_mm < 65536 and 1 <= f.hold <= 255):
            raise BvqError(f"encoder {encoder.name!r}: a memory needs near_mm 1..65535 and hold 1..255 ticks")
        if f.is_distance and (
            not f.edges or list(f.edges) != sorted(set(f.edges)) or not 0 < f.edges[0] <= f.edges[-1] < 65536
        ):
            raise BvqError(f"encoder {encoder.name!r}: distance edges must rise strictly within 1..65535 mm")


    if sum(f.kind == "memory" for f in encoder.features) > 1:
        raise BvqError(f"encoder {encoder.name!r}: one memory at most (the board keeps one pair of counters)")


def memory_of(encoder: Encoder) -> Feature | None:
    """The encoder's memory feature, if it has one."""
    return next((f for f in encoder.features if f.kind == "memory"), None)


def get_encoder(name: str) -> Encoder:
    try:
        return ENCODERS[name]
    except KeyError:
        raise BvqError(f"unknown state encoder {name!r} (choose from {', '.join(ENCODERS)})") from None
