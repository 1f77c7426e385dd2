"""The serial link's C files (``bvq_telemetry.h``, ``bvq_link.h/.c``) from :mod:`bvq.telemetry.fields`.

In codegen, not telemetry: one template environment, and telemetry never imports codegen.

>>> h = render_telemetry_header()
>>> "#define BVQ_TLM_VERSION 1" in h and "bvq_tlm_encode_telemetry" in h
True
"""

from __future__ import annotations

import textwrap
from dataclasses import asdict, dataclass
from itertools import combinations

from bvq.codegen.render import render
from bvq.telemetry import crc, fields

TEMPLATE = "bvq_telemetry.h.j2"

#: Generated C is read on phones too: lines aim at 72 columns.
WIDTH = 72


def _c_ident(name: str) -> str:
    if not name.isidentifier() or not name.isascii() or name != name.lower():
        raise ValueError(f"{name!r} is not a lower-case C identifier")
    return name


def _break_cost(before: str, after: str) -> int:
    """How much a line break between two words hurts reading."""
    if before.endswith("."):
        return 0
    if before[-1] in ";:":
        return 4
    if before[-1] in ",)" or after.startswith("("):
        return 8
    return 20


def wrap_text(text: str, room: int, last_room: int | None = None) -> list[str]:
    """``text`` in as few lines of ``room`` columns as it takes (the last
    one ``last_room``), broken where it reads best: after a sentence or a
    clause rather than mid-phrase, and into lines of even length, so a
    doc does not end in one orphaned word.

    >>> wrap_text("left motor duty, signed counts (Mega 0..255, STM32 0..1000)", 40)
    ['left motor duty, signed counts', '(Mega 0..255, STM32 0..1000)']
    """
    words = text.split()
    last_room = room if last_room is None else last_room
    if any(len(w) > last_room for w in words):  # no way to fit: wrap, overlong
        return textwrap.wrap(text, room, break_long_words=False)

    def lines_at(cuts: tuple[int, ...]) -> list[str]:
        b = (0, *cuts, len(words))
        return [" ".join(words[i:j]) for i, j in zip(b, b[1:])]

    def fits(lines: list[str]) -> bool:
        return all(len(ln) <= room for ln in lines) and len(lines[-1]) <= last_room

    def cost(lines: list[str]) -> float:
        lens = [len(ln) for ln in lines]
        breaks = sum(_break_cost(a, b.split()[0]) for a, b in zip(lines, lines[1:]))
        return (max(lens) - min(lens)) / 4 + breaks

    for n in range(1, len(words) + 1):
        if n > 4:  # docs are a sentence or two; past that, plain greedy
            return textwrap.wrap(text, min(room, last_room), break_long_words=False)
        found = [ln for ln in map(lines_at, combinations(range(1, len(words)), n - 1))
                 if fits(ln)]
        if found:
            return min(found, key=cost)
    raise AssertionError("unreachable")


def c_comment(text: str, indent: str = "", width: int = WIDTH) -> str:
    """``/* text */``, on one line if it fits in ``width`` columns, else
    wrapped by :func:`wrap_text`.

    >>> print(c_comment("one two three, four five", "  ", 24))
      /* one two three,
       * four five */
    """
    one = f"{indent}/* {text} */"
    if len(one) <= width:
        return one
    room = width - len(indent) - 3  # after "/* " or " * "
    lines = wrap_text(text, room, room - 3)  # the last one ends in " */"
    rest = [f"{indent} * {ln}" for ln in lines[1:]]
    return "\n".join([f"{indent}/* {lines[0]}", *rest]) + " */"


def c_members(m: fields.Message, indent: str = "    ", width: int = WIDTH) -> str:
    """The struct members of ``m`` with their docs: each doc beside its
    member if every one fits there, else each on its own line(s) above."""
    decls = [f"{indent}{f.ctype} {f.name};" for f in m.fields]
    beside = [f"{d} /* {f.doc} */" for d, f in zip(decls, m.fields)]
    if all(len(ln) <= width for ln in beside):
        return "\n".join(beside)
    return "\n".join(f"{c_comment(f.doc, indent, width)}\n{d}"
                     for d, f in zip(decls, m.fields))


def render_telemetry_header() -> str:
    """The C99 header (encoder, decoder, CRC, COBS) for the current protocol version."""
    for m in fields.MESSAGES:
        _c_ident(m.name)
        for f in m.fields:
            _c_ident(f.name)
    flags = [(n.upper(), bit) for bit, n in fields.FLAG_NAMES.items()]
    return render(TEMPLATE, {
        "version": fields.PROTOCOL_VERSION,
        "messages": fields.MESSAGES,
        "max_raw": fields.MAX_RAW_SIZE,
        "max_frame": fields.MAX_FRAME_SIZE,
        "header_size": fields.HEADER_SIZE,
        "flags": flags,
        "crc_name": crc.NAME,
        "crc_poly": f"0x{crc.POLY:04X}",
        "crc_init": f"0x{crc.INIT:04X}",
        "crc_check": f"0x{crc.CHECK:04X}",
        "c_comment": c_comment,
        "c_members": c_members,
    })


DEFAULT_BAUD = 115200
DEFAULT_HIL_TIMEOUT_MS = 90  # + up to 2 ms of millis() steps: motors off within 100 ms


def render_link_files(telemetry_every: int = 1, hil_timeout_ms: int = DEFAULT_HIL_TIMEOUT_MS,
                      baud: int = DEFAULT_BAUD) -> dict[str, str]:
    """``bvq_telemetry.h``, ``bvq_link.h`` and ``bvq_link.c`` for a firmware export.

    ``telemetry_every``: one frame per that many 50 Hz ticks (1 = 50 Hz; a 35-byte frame at
    50 Hz is 1750 B/s, 15 % of 115200 baud). ``hil_timeout_ms``: motors stop when the HIL host
    goes quiet that long.
    """
    if not (1 <= telemetry_every <= 255):
        raise ValueError("telemetry_every must be 1..255 ticks")
    if not (10 <= hil_timeout_ms <= 65535):
        raise ValueError("hil_timeout_ms must be 10..65535")
    ctx = {"telemetry_every": telemetry_every, "hil_timeout_ms": hil_timeout_ms, "baud": baud}
    return {
        "bvq_telemetry.h": render_telemetry_header(),
        "bvq_link.h": render("bvq_link.h.j2", ctx),
        "bvq_link.c": render("bvq_link.c.j2", ctx),
    }


@dataclass(frozen=True)
class TelemetryOptions:
    """What a firmware export sends: one frame per ``telemetry_every`` ticks at ``baud``."""

    telemetry_every: int = 1
    hil_timeout_ms: int = DEFAULT_HIL_TIMEOUT_MS
    baud: int = DEFAULT_BAUD

    def files(self) -> dict[str, str]:
        return render_link_files(**asdict(self))
