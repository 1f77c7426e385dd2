"""``bvq emulate``: a robot without hardware. Export a policy for a board, build it, and run the
firmware in the board's emulator with its UART on a pseudo-terminal, so ``bvq monitor --port``
and ``bvq hil --port`` work against it as against a board.

The emulator is the runner the board's module names (``Board.emulator``, :mod:`bvq.verify.runners`):
simavr for the AVR boards (the sketch runs paced to the wall clock, so telemetry rates and HIL
timeouts mean what they say; the Sharp inputs sit at fixed voltages), QEMU's machine for the
Makefile projects (their ``make emu`` image, which replaces the ADC by a fixed sweep: QEMU models
none).

A simavr board can also play given Sharp units (:class:`Unit`): each ADC input follows a unit's
curve for the distance named in a target file, the test's stand-in for the flat target a
calibration asks the user to place (docs/robot.md, "Calibrating the Sharps").
"""

from __future__ import annotations

import contextlib
import math
import os
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from bvq.boards import Board
from bvq.codegen.export import export
from bvq.errors import BvqError
from bvq.pipeline import sharp
from bvq.pipeline.policy import Policy
from bvq.verify import firmware, tools
from bvq.verify.runners import runner_for

#: Sharp outputs on the two ADC inputs by default: about 30 cm left and 50 cm right
DEFAULT_MV = (920, 600)
NAME = "bvq_robot"


def check_tools(board: Board) -> None:
    """One line naming what to install when the board's build or emulator is missing."""
    if board.emulator is None or board.build is None:
        raise BvqError(f"{board.name} has no emulator to run firmware in")
    need = tools.missing(*board.build.tools, *runner_for(board).tools)
    if need:
        raise BvqError(f"bvq emulate --target {board.name} needs {', '.join(need)} "
                       f"(Debian: apt-get install {board.emulator.package} and the board's toolchain, as in .ci/run)")


@dataclass(frozen=True)
class Unit:
    """Two Sharp units for the emulated board to play (None: the typical unit) and the file that
    says how far the target is: one number in cm (both sensors) or two (left right); missing or
    unreadable: nothing in range."""

    left: sharp.Curve | None
    right: sharp.Curve | None
    target_file: Path

    def mv(self) -> tuple[int, int]:
        """Each unit's output, mV, for the distance in the target file now."""
        try:
            cms = [float(x) for x in self.target_file.read_text().split()]
        except (OSError, ValueError):
            cms = []
        cms = (cms * 2)[:2] if cms and all(math.isfinite(c) and c >= 0 for c in cms) else []
        out = []
        for k, curve in enumerate((self.left, self.right)):
            if not cms:
                out.append(round(sharp.V_FLOOR * 1000))
            else:
                out.append(round((curve or sharp).voltage(cms[k]) * 1000))
        return out[0], out[1]


#: how often the player turns the target file into the harness's voltages, s (wall clock)
PLAY_S = 0.02


@contextlib.contextmanager
def playing(unit: Unit, work: Path) -> Iterator[Path]:
    """A thread writing ``unit``'s voltages for the target file's distance into the mV file the
    pty harness polls (``BVQ_MV_FILE``, set for the emulator this starts); yields that file."""
    mv_file, stop = work / "adc_mv.txt", threading.Event()

    def play() -> None:
        last = None
        while True:
            mv = unit.mv()
            if mv != last:
                tmp = mv_file.with_suffix(".tmp")
                tmp.write_text(f"{mv[0]} {mv[1]}\n")
                os.replace(tmp, mv_file)  # the harness never reads half a line
                last = mv
            if stop.wait(PLAY_S):
                return

    thread = threading.Thread(target=play, daemon=True)
    thread.start()
    old = os.environ.get("BVQ_MV_FILE")
    os.environ["BVQ_MV_FILE"] = str(mv_file)  # the harness's one optional input (simavr_pty.c)
    try:
        yield mv_file
    finally:
        stop.set()
        thread.join()
        if old is None:
            os.environ.pop("BVQ_MV_FILE", None)
        else:
            os.environ["BVQ_MV_FILE"] = old


@contextlib.contextmanager
def running(board: Board, policy: Policy, work: Path, mv: tuple[int, int] = DEFAULT_MV,
            unit: Unit | None = None) -> Iterator[str]:
    """Build and start the firmware (its Sharp inputs at ``mv``, or playing ``unit``); yields
    the pty path; stops the emulator on exit."""
    check_tools(board)
    runner = runner_for(board)
    if unit is not None and not runner.sets_adc:
        raise BvqError(f"{board.name} runs in {board.emulator.kind}, whose ADC bvq cannot set: play a unit on a "
                       "simavr board (arduino-mega, -uno, -nano)")
    out = work / "firmware"
    export(policy, board.name, out, force=True)
    elf = runner.image(board, out, NAME) or firmware.build(board, out, NAME, work / "build")
    with contextlib.ExitStack() as stack:
        if unit is not None:
            stack.enter_context(playing(unit, work))
        yield stack.enter_context(runner.serve(board, elf, work, unit.mv() if unit else mv))
