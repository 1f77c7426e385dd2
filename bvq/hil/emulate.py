"""``bvq emulate``: a robot without hardware. Export a policy for a board, build it, and run the
firmware in the board's emulator with its UART on a pseudo-terminal, so ``bvq monitor --port``
and ``bvq hil --port`` work against it as against a board.

The emulator is the runner the board's module names (``Board.emulator``, :mod:`bvq.verify.runners`):
simavr for the AVR boards (the sketch runs paced to the wall clock, so telemetry rates and HIL
timeouts mean what they say; the Sharp inputs sit at fixed voltages), QEMU's machine for the
Makefile projects (their ``make emu`` image, which replaces the ADC by a fixed sweep: QEMU models
none).
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Iterator

from bvq.boards import Board
from bvq.codegen.export import export
from bvq.errors import BvqError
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


@contextlib.contextmanager
def running(board: Board, policy: Policy, work: Path, mv: tuple[int, int] = DEFAULT_MV) -> Iterator[str]:
    """Build and start the firmware; yields the pty path; stops the emulator on exit."""
    check_tools(board)
    runner = runner_for(board)
    out = work / "firmware"
    export(policy, board.name, out, force=True)
    elf = runner.image(board, out, NAME) or firmware.build(board, out, NAME, work / "build")
    with runner.serve(board, elf, work, mv) as port:
        yield port
