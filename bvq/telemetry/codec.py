"""Frames on the wire and the streaming decoder.

A frame is ``0x00 | COBS(version, type, fields..., crc16_be) | 0x00``. The leading delimiter
costs one byte and makes a receiver resynchronise right after any garbage (a boot message,
a half frame from before a reset) instead of losing the next frame with it.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import Iterable, Mapping, NamedTuple

from bvq.telemetry import cobs
from bvq.telemetry.crc import crc16
from bvq.telemetry.fields import BY_NAME, BY_TYPE, FLAG_TX_OVERFLOW, HEADER_SIZE, MAX_RAW_SIZE, PROTOCOL_VERSION, Message


class Packet(NamedTuple):
    message: Message
    values: dict[str, int]

    @property
    def name(self) -> str:
        return self.message.name


def _message(m: Message | str) -> Message:
    return BY_NAME[m] if isinstance(m, str) else m


def pack(message: Message | str, values: Mapping[str, int]) -> bytes:
    """The unstuffed frame: header, fields (little-endian), CRC-16 (big-endian)."""
    m = _message(message)
    missing = [f.name for f in m.fields if f.name not in values]
    extra = sorted(set(values) - {f.name for f in m.fields})
    if missing or extra:
        raise ValueError(f"{m.name}: missing fields {missing}, unknown fields {extra}")
    for f in m.fields:
        v = values[f.name]
        if not (f.lo <= v <= f.hi):
            raise ValueError(f"{m.name}.{f.name} = {v} outside {f.wire} range {f.lo}..{f.hi}")
    body = bytes((PROTOCOL_VERSION, m.type_id)) + struct.pack(m.struct_format, *(values[f.name] for f in m.fields))
    return body + crc16(body).to_bytes(2, "big")


def encode(message: Message | str, values: Mapping[str, int]) -> bytes:
    """The bytes to put on the wire for one message."""
    return b"\x00" + cobs.encode(pack(message, values)) + b"\x00"


class Rejected(Exception):
    """Why a chunk between delimiters is not a frame (internal to :func:`unpack`)."""

    def __init__(self, kind: str):
        super().__init__(kind)
        self.kind = kind


def unpack(raw: bytes) -> Packet:
    """An unstuffed frame back to a :class:`Packet`; raises :class:`Rejected` with a counter name."""
    if len(raw) < HEADER_SIZE + 2:
        raise Rejected("malformed")
    if raw[0] != PROTOCOL_VERSION:
        raise Rejected("bad_version")
    m = BY_TYPE.get(raw[1])
    if m is None:
        raise Rejected("unknown_type")
    if len(raw) != m.raw_size:
        raise Rejected("malformed")
    if crc16(raw[:-2]) != int.from_bytes(raw[-2:], "big"):
        raise Rejected("crc_errors")
    vals = struct.unpack(m.struct_format, raw[HEADER_SIZE:-2])
    return Packet(m, {f.name: v for f, v in zip(m.fields, vals)})


def decode(frame: bytes) -> Packet:
    """One complete wire frame (with or without its delimiters) to a packet; ValueError if bad."""
    raw = cobs.decode(frame.strip(b"\x00"))
    if raw is None:
        raise ValueError("not valid COBS")
    try:
        return unpack(raw)
    except Rejected as e:
        raise ValueError(e.kind) from None


@dataclass
class Stats:
    """What a receiver has seen. ``dropped`` counts every telemetry frame not received: the
    sequence gaps (a frame the robot skipped for a full TX buffer keeps its number, so it leaves
    a gap as a frame lost on the line does) and, from firmware that did not number a skipped
    frame, one for each ``tx_overflow`` flag that follows no gap."""

    bytes: int = 0
    frames: int = 0  #: accepted packets, every type
    crc_errors: int = 0  #: right version, type and length, wrong CRC
    malformed: int = 0  #: not COBS, wrong length, or too long: garbage or a cut frame
    bad_version: int = 0
    unknown_type: int = 0
    dropped: int = 0  #: telemetry frames not received: sequence gaps (modulo 65536), unnumbered skips
    robot_skips: int = 0  #: frames flagged ``tx_overflow``: the robot skipped one or more before them
    duplicates: int = 0  #: a sequence number repeated
    by_type: dict[str, int] = field(default_factory=dict)


class StreamDecoder:
    """Feed it bytes as they arrive, in any chunking; it returns whole packets.

    Garbage and cut frames are dropped at the next 0x00 and counted; a chunk longer than any
    frame is discarded without being buffered, so memory stays bounded whatever arrives.
    Sequence gaps are tracked per message type that has a ``seq`` field and is sent by the
    robot (telemetry, HIL decisions).
    """

    def __init__(self) -> None:
        self.stats = Stats()
        self._buf = bytearray()
        self._overflow = False
        self._last_seq: dict[int, int] = {}

    def feed(self, data: bytes) -> list[Packet]:
        out: list[Packet] = []
        self.stats.bytes += len(data)
        start = 0
        while True:
            z = data.find(b"\x00", start)
            piece = data[start:] if z < 0 else data[start:z]
            if not self._overflow:
                if len(self._buf) + len(piece) > MAX_RAW_SIZE + 1:
                    self._overflow = True
                    self._buf.clear()
                else:
                    self._buf += piece
            if z < 0:
                return out
            pkt = self._chunk()
            if pkt is not None:
                out.append(pkt)
            start = z + 1

    def _chunk(self) -> Packet | None:
        chunk, overflow = bytes(self._buf), self._overflow
        self._buf.clear()
        self._overflow = False
        if overflow:
            self.stats.malformed += 1
            return None
        if not chunk:
            return None  # back-to-back delimiters
        raw = cobs.decode(chunk)
        try:
            if raw is None:
                raise Rejected("malformed")
            pkt = unpack(raw)
        except Rejected as e:
            setattr(self.stats, e.kind, getattr(self.stats, e.kind) + 1)
            return None
        self.stats.frames += 1
        self.stats.by_type[pkt.name] = self.stats.by_type.get(pkt.name, 0) + 1
        self._track_seq(pkt)
        return pkt

    def _track_seq(self, pkt: Packet) -> None:
        m = pkt.message
        if m.direction != "robot->host" or "seq" not in pkt.values:
            return
        seq = pkt.values["seq"]
        last = self._last_seq.get(m.type_id)
        self._last_seq[m.type_id] = seq
        skipped = bool(pkt.values.get("flags", 0) & FLAG_TX_OVERFLOW)
        self.stats.robot_skips += skipped
        if last is None:
            return
        gap = (seq - last - 1) & 0xFFFF
        if gap == 0xFFFF:
            self.stats.duplicates += 1
        elif gap < 0x8000:
            # a skip behind no gap: firmware that did not number it; at least one frame
            self.stats.dropped += gap or int(skipped)
        # a jump of half the sequence space or more backwards: the robot restarted; not a drop

    def reset_sequence(self) -> None:
        """Forget sequence numbers (after a reconnect the robot may have restarted)."""
        self._last_seq.clear()


def iter_packets(chunks: Iterable[bytes], decoder: StreamDecoder | None = None):
    d = decoder or StreamDecoder()
    for c in chunks:
        yield from d.feed(c)
