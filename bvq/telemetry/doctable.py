"""The byte-layout tables of ``docs/telemetry.md``, generated from :mod:`bvq.telemetry.fields`
(a test checks the document holds exactly this text, so the spec cannot drift either)."""

from __future__ import annotations

from bvq.telemetry.fields import HEADER_SIZE, MESSAGES, Message


def message_table(m: Message) -> str:
    rows = [
        f"#### `{m.name}` — type 0x{m.type_id:02X}, {m.direction}",
        "",
        m.doc,
        "",
        "| offset | field | type | meaning |",
        "|---:|---|---|---|",
        "| 0 | version | u8 | protocol version |",
        f"| 1 | type | u8 | 0x{m.type_id:02X} |",
    ]
    off = HEADER_SIZE
    for f in m.fields:
        rows.append(f"| {off} | {f.name} | {f.wire} | {f.doc} |")
        off += f.size
    rows.append(f"| {off} | crc | u16 big-endian | CRC-16/CCITT-FALSE of bytes 0..{off - 1} |")
    rows += ["", f"Unstuffed {m.raw_size} bytes; on the wire {m.frame_size} bytes (0x00, COBS, 0x00)."]
    return "\n".join(rows)


def layout_markdown() -> str:
    return "\n\n".join(message_table(m) for m in MESSAGES) + "\n"
