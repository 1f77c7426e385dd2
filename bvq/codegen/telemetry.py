"""The serial link's C files (``bvq_telemetry.h``, ``bvq_link.h/.c``) from :mod:`bvq.telemetry.fields`.

In codegen, not telemetry: one template environment, and telemetry never imports codegen.

>>> h = render_telemetry_header()
>>> "#define BVQ_TLM_VERSION 2" in h and "bvq_tlm_encode_telemetry" in h
True
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from bvq.codegen.cemit import WIDTH, c_comment, c_ident
from bvq.codegen.render import render
from bvq.errors import BvqError
from bvq.telemetry import crc, fields

TEMPLATE = "bvq_telemetry.h.j2"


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
        c_ident(m.name, "message name", lower=True)
        for f in m.fields:
            c_ident(f.name, "field name", lower=True)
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
                      baud: int = DEFAULT_BAUD, online: bool = False, host_commands: bool = True) -> dict[str, str]:
    """``bvq_telemetry.h``, ``bvq_link.h`` and ``bvq_link.c`` for a firmware export.

    ``telemetry_every``: one frame per that many 50 Hz ticks (1 = 50 Hz; a 35-byte frame at
    50 Hz is 1750 B/s, 15 % of 115200 baud). ``hil_timeout_ms``: motors stop when the HIL host
    goes quiet that long. ``online``: the link also commands the learner and reads its table
    out (LEARN, TABLE_REQ; docs/online.md). ``host_commands`` False: the receive path is left out,
    a robot that only talks (no HIL, GOAL or LEARN; docs/telemetry.md, "What the link trusts").
    """
    if not (1 <= telemetry_every <= 255):
        raise ValueError("telemetry_every must be 1..255 ticks")
    if not (10 <= hil_timeout_ms <= 65535):
        raise ValueError("hil_timeout_ms must be 10..65535")
    if online and not host_commands:
        raise BvqError("--no-host-commands builds a frozen robot that only talks: not with --online-learning "
                       "(its LEARN and TABLE_REQ are host commands)")
    ctx = {"telemetry_every": telemetry_every, "hil_timeout_ms": hil_timeout_ms, "baud": baud, "online": online,
           "host_commands": host_commands}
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
    #: the board reads host frames (HIL, GOAL, LEARN); False compiles the receive path out
    host_commands: bool = True

    def files(self, online: bool = False) -> dict[str, str]:
        return render_link_files(**asdict(self), online=online)
