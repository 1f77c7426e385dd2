"""What every runner and builder does, whatever it runs on: the one interface behind which each
execution kind (host gcc, simavr, QEMU, ...) and each build kind (arduino-builder, make) lives.

A board names its runner by its recipe's kind (``Emulator.kind``, ``Build.kind``); the checks,
``bvq emulate`` and the firmware builds ask :mod:`bvq.verify.runners` for it and never compare
kinds themselves. A new kind is one module here (or a plugin's) defining ``RUNNERS`` or ``BUILDERS``.
"""

from __future__ import annotations

import subprocess
from abc import ABC, abstractmethod
from pathlib import Path
from typing import ContextManager, NamedTuple

import numpy as np

from bvq.boards import Board
from bvq.errors import BvqError
from bvq.verify import tools


class Run(NamedTuple):
    """What a harness answered: its records, and the cycles it counted (empty: it counts none)."""

    raw: bytes
    cycles: np.ndarray


def no_cycles(raw: bytes) -> Run:
    return Run(raw, np.array([], dtype=np.uint32))


def stop(proc: subprocess.Popen | None) -> None:
    """Stop an emulator started for a pty: SIGTERM, then SIGKILL if it lingers; by its own PID."""
    if proc is not None and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


class Runner(ABC):
    """Runs the portable core's harnesses (decision vectors, tick sequences, the learner) and, for
    an emulator, a board's built firmware with its UART on a pseudo-terminal."""

    kind: str = ""
    #: executables it needs besides the board's compiler ("libsimavr" stands for the headers)
    tools: tuple[str, ...] = ()
    #: the exported sketch's tick-by-tick check (:mod:`bvq.verify.sketch`) runs in it
    runs_sketch: bool = False
    #: ``bvq emulate --mv`` sets the voltages on its ADC inputs
    sets_adc: bool = False

    def missing(self, board: Board | None) -> list[str]:
        """What is not installed of the board's compiler and this runner's tools."""
        return tools.missing(*((board.core_cc.cc,) if board is not None else ()), *self.tools)

    @abstractmethod
    def where(self, board: Board | None) -> str:
        """Where the code runs, for the summary ("simavr atmega2560")."""

    def label(self, board: Board | None) -> str:
        """The check's name: the compiler and where its code runs."""
        return f"{board.core_cc.cc} -Os, {self.where(board)}"

    @abstractmethod
    def program(self, board: Board | None, core: Path, work: Path) -> Path:
        """The core (``core``: a bare-core export) built into this runner's vector harness."""

    @abstractmethod
    def decisions(self, board: Board | None, program: Path, work: Path, v: np.ndarray) -> Run:
        """``bvq_decide`` on each of the vectors ``v`` (rows adc_l, adc_r, bearing, flags)."""

    @abstractmethod
    def ticks(self, board: Board | None, program: Path, work: Path, seq: np.ndarray) -> Run:
        """The whole tick on each record of ``seq`` (:data:`bvq.verify.sequences.RECORD_IN`)."""

    @abstractmethod
    def learner(self, board: Board | None, src: Path, stream: bytes, work: Path) -> Run:
        """The learner's harness (``harness/learn_main.c``) built against ``src`` and fed ``stream``."""

    def latency(self, board: Board, program: Path, work: Path, v: np.ndarray) -> tuple[dict, str] | None:
        """(row extras, note) measuring one ``bvq_decide`` when the run counts no cycles (None: nothing)."""
        return None

    def image(self, board: Board, export_dir: Path, name: str) -> Path | None:
        """The emulator's own build of the export (None: it runs the board's ordinary build)."""
        return None

    def serve(self, board: Board, elf: Path, work: Path, mv: tuple[int, int]) -> ContextManager[str]:
        """Run a built firmware with its UART on a pty (``mv`` on its Sharp inputs, if it
        :attr:`sets_adc`): ``with`` it for the pty's path; the emulator stops on exit."""
        raise BvqError(f"{board.name}: {self.kind} runs no firmware on a serial port")


class Builder(ABC):
    """Builds a board's exported folder into an ELF."""

    kind: str = ""

    @abstractmethod
    def build(self, board: Board, export_dir: Path, name: str, work: Path) -> Path:
        """The ELF of ``export_dir`` (a ``bvq export`` of ``board`` named ``name``), built in ``work``."""
