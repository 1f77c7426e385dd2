"""Render ``firmware_templates/bvq_telemetry.h.j2`` from :mod:`bvq.telemetry.fields`.

>>> h = render_telemetry_header()
>>> "#define BVQ_TLM_VERSION 1" in h and "bvq_tlm_encode_telemetry" in h
True
"""

from __future__ import annotations

from pathlib import Path

import jinja2

from bvq.telemetry import crc, fields

TEMPLATE_DIR = Path(__file__).resolve().parents[2] / "firmware_templates"
TEMPLATE = "bvq_telemetry.h.j2"


def _c_ident(name: str) -> str:
    if not name.isidentifier() or not name.isascii() or name != name.lower():
        raise ValueError(f"{name!r} is not a lower-case C identifier")
    return name


def render_telemetry_header() -> str:
    """The C99 header (encoder, decoder, CRC, COBS) for the current protocol version."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    for m in fields.MESSAGES:
        _c_ident(m.name)
        for f in m.fields:
            _c_ident(f.name)
    flags = [(n.upper(), bit) for bit, n in fields.FLAG_NAMES.items()]
    return env.get_template(TEMPLATE).render(
        version=fields.PROTOCOL_VERSION,
        messages=fields.MESSAGES,
        max_raw=fields.MAX_RAW_SIZE,
        max_frame=fields.MAX_FRAME_SIZE,
        header_size=fields.HEADER_SIZE,
        flags=flags,
        crc_name=crc.NAME,
        crc_poly=f"0x{crc.POLY:04X}",
        crc_init=f"0x{crc.INIT:04X}",
        crc_check=f"0x{crc.CHECK:04X}",
    )
