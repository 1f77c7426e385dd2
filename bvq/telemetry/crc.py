"""CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, xorout 0, check 0x29B1.

The bitwise loop is the same as the C one in ``bvq_telemetry.h.j2`` (no table: 0 bytes of RAM
or flash for a table on the AVR).
"""

from __future__ import annotations

NAME = "CRC-16/CCITT-FALSE"
POLY = 0x1021
INIT = 0xFFFF
CHECK = 0x29B1  #: crc16(b"123456789")


def crc16(data: bytes, crc: int = INIT) -> int:
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ POLY) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc
