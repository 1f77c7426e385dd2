"""simavr: the AVR boards' execution kind. The core in the GPIOR harness (``harness/avr_main.c``,
driven by ``harness/simavr_runner.c``, which counts the cycles of every call), and a built sketch
with UART0 on a pseudo-terminal (``harness/simavr_pty.c``): a board on your desk.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import time
from pathlib import Path
from typing import Iterator

import numpy as np

from bvq.boards import Board
from bvq.errors import BvqError
from bvq.pipeline.targets import TICK_US
from bvq.verify import tools
from bvq.verify.runners.base import Run, Runner, stop

#: the clock of every AVR board bvq has (simavr_load.h runs its cores at it)
F_CPU = 16_000_000
#: the GPIOR harness's commands: a decision vector, a tick record
DECIDE, TICK = 1, 2


class SimavrRunner(Runner):
    kind = "simavr"
    tools = ("gcc", "libsimavr")
    runs_sketch = True
    sets_adc = True

    def where(self, board: Board) -> str:
        return f"simavr {board.emulator.mcu}"

    def program(self, board: Board, core: Path, work: Path) -> Path:
        return tools.build_avr_core(board.core_cc, core, work / f"avr_core-{board.emulator.mcu}.elf")

    def decisions(self, board: Board, program: Path, work: Path, v: np.ndarray) -> Run:
        rec = np.zeros(len(v), dtype=[("c", "u1"), ("l", "<u2"), ("r", "<u2"), ("b", "<u2"), ("f", "u1")])
        rec["c"], rec["l"], rec["r"], rec["b"], rec["f"] = DECIDE, v[:, 0], v[:, 1], v[:, 2], v[:, 3]
        return self._run(board, program, work, work / "avr", rec.tobytes() + b"\0")

    def ticks(self, board: Board, program: Path, work: Path, seq: np.ndarray) -> Run:
        rec = np.zeros(len(seq), dtype=[("c", "u1"), ("s", seq.dtype)])
        rec["c"], rec["s"] = TICK, seq
        return self._run(board, program, work, work / "avr", rec.tobytes() + b"\0")

    def learner(self, board: Board, src: Path, stream: bytes, work: Path) -> Run:
        cc, elf = board.core_cc, src / "learn.elf"
        tools.run([cc.cc, *cc.flags, *tools.LEARN_FLAGS, "-I", src, "-o", elf, tools.LEARN_HARNESS, src / "bvq_learn.c"],
                  what=f"{cc.cc} build")
        return self._run(board, elf, work, src / "learn", stream)

    def _run(self, board: Board, elf: Path, work: Path, stem: Path, stream: bytes) -> Run:
        """``stream`` through the harness (built once per ``work``); files ``stem``.in/.out/.cyc."""
        runner = work / "simavr_runner"
        if not runner.is_file():
            tools.build_simavr_runner(runner)
        fin, fout, fcyc = (stem.with_suffix(s) for s in (".in", ".out", ".cyc"))
        fin.write_bytes(stream)
        tools.run([runner, "core", board.emulator.mcu, elf, fin, fout, fcyc, *map(hex, board.emulator.gpior)],
                  what="simavr run", timeout=900)
        return Run(fout.read_bytes(), np.fromfile(fcyc, dtype="<u4"))

    @contextlib.contextmanager
    def serve(self, board: Board, elf: Path, work: Path, mv: tuple[int, int]) -> Iterator[str]:
        harness = tools.build_simavr_pty(work / "simavr_pty")
        with SimavrBoard(harness, board.emulator.mcu, elf, work / "marks.txt", mv=mv, realtime=True) as b:
            yield b.port


class SimavrBoard:
    """``with SimavrBoard(harness, mcu, elf, log) as b: b.port`` is the pty to open; ``mcu`` is
    the simavr core (the board's ``emulator.mcu``). The EEPROM's bytes at power-up come from the
    file ``eeprom_in`` (else it is erased), and it is written to ``eeprom_out`` when the board stops."""

    env: dict[str, str] | None = None  #: the harness's environment (None: this process's)

    def __init__(self, harness: Path, mcu: str, elf: Path, log: Path, seconds: float = 0, mv=(1000, 1000),
                 realtime: bool = False, watch: tuple[int, ...] = (), eeprom_in: Path | None = None,
                 eeprom_out: Path | None = None):
        self.cmd = [str(harness), mcu, str(elf), str(seconds), str(log), str(mv[0]), str(mv[1]),
                    "1" if realtime else "0", *(hex(a) for a in watch)]
        files = {k: str(v) for k, v in {"BVQ_EEPROM_IN": eeprom_in, "BVQ_EEPROM_OUT": eeprom_out}.items() if v}
        self.env = {**os.environ, **files} if files else None
        self.log = Path(log)
        self.proc: subprocess.Popen | None = None
        self.port = ""

    def __enter__(self) -> "SimavrBoard":
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                                     env=self.env)
        deadline = time.monotonic() + 10
        assert self.proc.stdout is not None
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            if line.startswith("pty "):
                self.port = line.split()[1]
                return self
        self.__exit__(None, None, None)
        raise BvqError("simavr harness did not report its pty")

    def __exit__(self, *exc) -> None:
        stop(self.proc)  # the harness closes its log on SIGTERM

    def wait(self, timeout: float) -> int:
        assert self.proc is not None
        return self.proc.wait(timeout)


def read_log(path: str | os.PathLike):
    """(marks [(value, cycle)], writes [(addr, value, cycle)]) from the pty harness's log."""
    marks, writes = [], []
    for line in Path(path).read_text().splitlines():
        p = line.split()
        if p[0] == "m":
            marks.append((int(p[1]), int(p[2])))
        elif p[0] == "w":
            writes.append((int(p[1]), int(p[2]), int(p[3])))
    return marks, writes


def tick_jitter(marks, period_cycles: int = F_CPU * TICK_US // 1_000_000) -> dict[str, float]:
    """Tick-start (mark 1) intervals against the nominal tick (20 ms), in microseconds."""
    starts = [c for v, c in marks if v == 1]
    d = [b - a for a, b in zip(starts, starts[1:])]
    if len(d) < 2:
        raise BvqError("fewer than three ticks in the simavr log")
    dev = [x - period_cycles for x in d]
    mean = sum(d) / len(d)
    sd = (sum((x - mean) ** 2 for x in d) / len(d)) ** 0.5
    us = 1e6 / F_CPU
    return {"ticks": len(starts), "mean_period_us": mean * us, "min_dev_us": min(dev) * us,
            "max_dev_us": max(dev) * us, "sd_us": sd * us}


RUNNERS = (SimavrRunner(),)
