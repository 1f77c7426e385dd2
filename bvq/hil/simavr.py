"""Run an AVR sketch ELF in simavr with UART0 on a pseudo-terminal: a board on your desk."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

from bvq.errors import BvqError
from bvq.pipeline.targets import TICK_US

#: the clock of every AVR board bvq has (simavr_load.h runs its cores at it)
F_CPU = 16_000_000


class SimavrBoard:
    """``with SimavrBoard(harness, mcu, elf, log) as b: b.port`` is the pty to open; ``mcu`` is
    the simavr core (the board's ``emulator.mcu``)."""

    def __init__(self, harness: Path, mcu: str, elf: Path, log: Path, seconds: float = 0, mv=(1000, 1000),
                 realtime: bool = False, watch: tuple[int, ...] = ()):
        self.cmd = [str(harness), mcu, str(elf), str(seconds), str(log), str(mv[0]), str(mv[1]),
                    "1" if realtime else "0", *(hex(a) for a in watch)]
        self.log = Path(log)
        self.proc: subprocess.Popen | None = None
        self.port = ""

    def __enter__(self) -> "SimavrBoard":
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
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
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()  # the harness closes its log on SIGTERM
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def wait(self, timeout: float) -> int:
        assert self.proc is not None
        return self.proc.wait(timeout)


def read_log(path: str | os.PathLike):
    """(marks [(value, cycle)], writes [(addr, value, cycle)]) from the harness log."""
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
