"""The portable core's checks on a runner (:mod:`bvq.verify.runners`): host gcc, or a board's emulated MCU
(avr-gcc in simavr, arm-none-eabi-gcc in QEMU, ...).

Two kinds of input for each: decision vectors (every boundary code against a rotating partner,
plus random ones; the cycles of every ``bvq_decide`` where the runner counts them, else its own
measure of one call), and random tick sequences through the board's whole tick (``bvq_sense`` +
``bvq_decide`` + ``bvq_settle``: odometry, bearing, arrival, guard, driven duties; with the cycles
of every tick's core work where the runner counts them).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bvq.boards import Board
from bvq.verify import sequences as sq
from bvq.verify.expected import RECORD, Shortcut
from bvq.verify.rows import Row
from bvq.verify.runners import Runner
from bvq.verify.vectors import row_from


def _cycles_note(row: Row, cyc: np.ndarray, mhz: float, what: str) -> None:
    if len(cyc):
        row.extra.update({f"{what}_cycles_min": int(cyc.min()), f"{what}_cycles_max": int(cyc.max()),
                          f"{what}_cycles_mean": float(cyc.mean()), "mhz": mhz})
        row.note += (f"; {what} {int(cyc.min())}-{int(cyc.max())} cycles = "
                     f"{cyc.min() / mhz:.1f}-{cyc.max() / mhz:.1f} us at {mhz:.0f} MHz")


def check_decisions(sc: Shortcut, v: np.ndarray, runner: Runner, board: Board | None, program: Path, work: Path,
                    note: str) -> Row:
    """Decision vectors (``v``: rows of :mod:`bvq.verify.vectors`' sets) through ``program``, the
    core built by ``runner`` for ``board`` (None: host gcc's), with the latency of a ``bvq_decide``."""
    run = runner.decisions(board, program, work, v)
    row = row_from(sc, v, np.frombuffer(run.raw, dtype=RECORD), runner.label(board), note,
                   board.name if board else "")
    _cycles_note(row, run.cycles, sc.p.target.f_cpu_hz / 1e6, "bvq_decide")
    if (lat := runner.latency(board, program, work, v)) is not None:
        row.extra.update(lat[0])
        row.note += lat[1]
    return row


def check_sequences(ctx: sq.SeqContext, runner: Runner, board: Board | None, program: Path, work: Path,
                    n_ticks: int, seed: int) -> Row:
    """``n_ticks`` random tick sequences through ``program`` (``board`` None: host gcc's build)."""
    seq = ctx.sequence(n_ticks, seed)
    want = ctx.expected(seq)
    run = runner.ticks(board, program, work, seq)
    got = ctx.answer(seq, run.raw)
    row = sq.row(ctx, want, got, f"{runner.label(board)}, tick sequences", board.name if board else ctx.p.target.name)
    _cycles_note(row, run.cycles, ctx.p.target.f_cpu_hz / 1e6, "sense+decide+settle")
    return row
