"""No telemetry frame is lost silently (issue 23, 6(a)): each AVR sketch in simavr, frozen and (on
the Mega) online, sends a frame on every one of 250 ticks, with its HELLOs (and the online board's
unasked LEARN_STATUSes) between them instead of in place of a frame; ``bvq monitor`` reads them
with 0 dropped. Before the fix the tick of each HELLO lost its frame (18 + 49 bytes do not fit the
64-byte TX buffer) and ``seq`` showed no gap."""

from __future__ import annotations

import time

import pytest
from toolchain import hil_policy, require, require_file

from bvq.boards import get_board
from bvq.codegen.export import ExportOptions, export
from bvq.codegen.online import OnlineOptions
from bvq.pipeline.defaults import resolve_policy
from bvq.pipeline import policy as pf
from bvq.telemetry.codec import StreamDecoder
from bvq.telemetry.fields import FLAG_TX_OVERFLOW
from bvq.telemetry.link import open_port
from bvq.verify.sketch import sketch_boards

pytestmark = pytest.mark.toolchain

TICKS = 250
CASES = [(b.name, False) for b in sketch_boards()] + [("arduino-mega", True)]


def _frames(port: str, n: int, timeout_s: float = 60.0):
    """The first ``n`` telemetry frames read from ``port`` after the first delimiter, and every
    packet read with them: a port opened late (a loaded host) may join the stream mid-frame, and
    what came before the reader is not the board's loss."""
    ser, dec, got = open_port(port, 115200), StreamDecoder(), []
    end = time.monotonic() + timeout_s
    synced = False
    try:
        while sum(p.name == "telemetry" for p in got) < n and time.monotonic() < end:
            data = ser.read(ser.in_waiting or 1)
            if not synced:
                z = data.find(b"\x00")
                synced, data = z >= 0, data[z + 1:] if z >= 0 else b""
            got += dec.feed(data)
    finally:
        ser.close()
    return got, dec.stats


@pytest.mark.parametrize("name,online", CASES, ids=[f"{n}-{'online' if o else 'frozen'}" for n, o in CASES])
def test_no_frame_lost_over_250_ticks(name, online, tmp_path):
    require("avr-gcc", "arduino-builder", "gcc")
    require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")
    from bvq.verify.firmware import build
    from bvq.verify.runners.simavr import SimavrBoard
    from bvq.verify.tools import build_simavr_pty

    board = get_board(name)
    pol = pf.load(resolve_policy(None)) if online else hil_policy()
    export(pol, name, tmp_path / "fw", ExportOptions(online=OnlineOptions() if online else None))
    elf = build(board, tmp_path / "fw", "bvq_robot", tmp_path / "build")
    with SimavrBoard(build_simavr_pty(tmp_path / "pty"), board.emulator.mcu, elf, tmp_path / "marks.txt",
                     mv=(900, 1400)) as b:
        got, stats = _frames(b.port, TICKS)
    tlm = [p.values for p in got if p.name == "telemetry"]
    assert len(tlm) == TICKS
    seqs, times = [v["seq"] for v in tlm], [v["time_ms"] for v in tlm]
    assert all(b - a == 1 for a, b in zip(seqs, seqs[1:])), seqs
    # a frame for every tick: millis() steps 20 ms a tick (19-21 by its 1.024 ms granularity)
    assert all(19 <= b - a <= 21 for a, b in zip(times, times[1:])), times
    assert not any(v["flags"] & FLAG_TX_OVERFLOW for v in tlm)
    assert stats.dropped == 0 and stats.crc_errors == 0 and stats.malformed == 0
    names = [p.name for p in got]
    assert names.count("hello") >= TICKS // 50 - 1, names  # one a second, between frames
    if online:
        assert names.count("learn_status") >= TICKS // 50 - 1, names
