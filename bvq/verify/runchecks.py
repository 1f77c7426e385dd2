"""The portable core on the emulated MCUs: avr-gcc in simavr, arm-none-eabi-gcc in QEMU.

Two kinds of input for each: decision vectors (every boundary code against a rotating partner,
plus random ones; the cycles of every ``bvq_decide``), and random tick sequences through the
board's whole tick (``bvq_sense`` + ``bvq_decide`` + ``bvq_settle``: odometry, bearing, arrival,
guard, driven duties; in simavr with the cycles of every tick's core work).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bvq.boards import Board
from bvq.verify import sequences as sq
from bvq.verify import tools
from bvq.verify.expected import RECORD, Shortcut
from bvq.verify.rows import Row


def _avr_programs(board: Board, core: Path, work: Path) -> tuple[Path, Path]:
    mcu = board.emulator.mcu
    return (tools.build_avr_core(board.core_cc, core, work / f"avr_core-{mcu}.elf"),
            tools.build_simavr_runner(work / "simavr_runner"))


def _avr_run(board: Board, core: Path, work: Path, stream: bytes) -> tuple[bytes, np.ndarray]:
    elf, runner = _avr_programs(board, core, work)
    (work / "avr.in").write_bytes(stream + b"\0")
    tools.run([runner, "core", board.emulator.mcu, elf, work / "avr.in", work / "avr.out", work / "avr.cyc"],
              what="simavr run", timeout=900)
    return (work / "avr.out").read_bytes(), np.fromfile(work / "avr.cyc", dtype="<u4")


def _cycles_note(row: Row, cyc: np.ndarray, mhz: float, what: str) -> None:
    if len(cyc):
        row.extra.update({f"{what}_cycles_min": int(cyc.min()), f"{what}_cycles_max": int(cyc.max()),
                          f"{what}_cycles_mean": float(cyc.mean()), "mhz": mhz})
        row.note += (f"; {what} {int(cyc.min())}-{int(cyc.max())} cycles = "
                     f"{cyc.min() / mhz:.1f}-{cyc.max() / mhz:.1f} us at {mhz:.0f} MHz")


def check_avr(sc: Shortcut, v: np.ndarray, core: Path, work: Path, board: Board, note: str) -> Row:
    """Decision vectors in simavr (``v``: the rows of bitexact's vector sets)."""
    from bvq.verify.bitexact import row_from

    rec = np.zeros(len(v), dtype=[("c", "u1"), ("l", "<u2"), ("r", "<u2"), ("b", "<u2"), ("f", "u1")])
    rec["c"], rec["l"], rec["r"], rec["b"], rec["f"] = 1, v[:, 0], v[:, 1], v[:, 2], v[:, 3]
    raw, cyc = _avr_run(board, core, work, rec.tobytes())
    row = row_from(sc, v, np.frombuffer(raw, dtype=RECORD), f"{board.core_cc.cc} -Os, simavr {board.emulator.mcu}",
                   note, board.name)
    _cycles_note(row, cyc, sc.p.target.f_cpu_hz / 1e6, "bvq_decide")
    return row


def check_arm(sc: Shortcut, v: np.ndarray, core: Path, work: Path, board: Board, note: str) -> Row:
    """Decision vectors in QEMU, and the instructions of a bvq_decide() call."""
    from bvq.verify.bitexact import row_from, vector_file

    machine = board.emulator.machine
    elf = tools.build_arm_vectors(board.core_cc, core, work / "arm_vectors.elf")
    got = _qemu_run(machine, elf, work, vector_file(v), RECORD)
    row = row_from(sc, v, got, f"{board.core_cc.cc} -Os, qemu {machine}", note, board.name)
    n, per = arm_instructions(machine, elf, v[-200:], work)
    row.extra = {"decide_instructions_mean": per, "latency_vectors": n}
    row.note += f"; bvq_decide {per:.1f} instructions (mean of {n} calls, qemu -singlestep exec trace)"
    return row


def _qemu_run(machine: str, elf: Path, work: Path, stream: bytes, dtype) -> np.ndarray:
    (work / "vin.bin").write_bytes(stream)
    (work / "vout.bin").unlink(missing_ok=True)
    tools.run(tools.qemu_cmd(machine, elf), cwd=work, what="qemu-system-arm run", timeout=900)
    return np.fromfile(work / "vout.bin", dtype=dtype)


#: functions whose executed instructions make up one bvq_decide() call on the Cortex-M3
DECIDE_FUNCS = ("bvq_decide", "bvq_mm", "bvq_adc_to_mm")


def arm_instructions(machine: str, elf: Path, v: np.ndarray, work: Path) -> tuple[int, float]:
    """Instructions per bvq_decide(): qemu runs one instruction per block (-singlestep) and logs
    each with its symbol (-d exec,nochain); we count the lines inside the decide functions."""
    from bvq.verify.bitexact import vector_file

    (work / "vin.bin").write_bytes(vector_file(v))
    log = work / "qemu-exec.log"
    tools.run(tools.qemu_cmd(machine, elf, ["-singlestep", "-d", "exec,nochain", "-D", str(log)]), cwd=work,
              what="qemu instruction trace", timeout=600)
    count = 0
    with open(log, errors="replace") as fh:
        for line in fh:
            if line.startswith("Trace") and line.rstrip().rsplit(" ", 1)[-1] in DECIDE_FUNCS:
                count += 1
    log.unlink()
    return len(v), count / len(v)


def check_sequences(ctx: sq.SeqContext, core: Path, work: Path, board: Board, n_ticks: int, seed: int) -> Row:
    """Random tick sequences through the core on the board's emulated MCU."""
    seq = ctx.sequence(n_ticks, seed)
    want = ctx.expected(seq)
    if board.emulator.kind == "simavr":
        rec = np.zeros(len(seq), dtype=[("c", "u1"), ("s", sq.RECORD_IN)])
        rec["c"], rec["s"] = 2, seq
        raw, cyc = _avr_run(board, core, work, rec.tobytes())
        where = f"simavr {board.emulator.mcu}"
    else:
        elf = tools.build_arm_vectors(board.core_cc, core, work / "arm_vectors.elf")
        raw, cyc = _qemu_run(board.emulator.machine, elf, work, sq.sequence_file(seq), "u1").tobytes(), np.array([])
        where = f"qemu {board.emulator.machine}"
    got = ctx.answer(seq, raw)
    row = sq.row(ctx, want, got, f"{board.core_cc.cc} -Os, {where}, tick sequences", board.name)
    _cycles_note(row, cyc, ctx.p.target.f_cpu_hz / 1e6, "sense+decide+settle")
    return row
