"""simavr for a board without a UART (the ATtiny85): the core's harnesses run as on any AVR
(:class:`~bvq.verify.runners.simavr.SimavrRunner`, at the board's GPIOR addresses), and the built
firmware runs in ``harness/simavr_softuart.c``, which decodes the bit-banged TX pin as a UART's
receiver would (a falling edge starts a byte, each bit sampled in its middle, counted in CPU
cycles) and writes the bytes to a pty: what ``bvq emulate`` and ``bvq monitor`` talk to.

The board names what the harness needs: its TX pin and Sharp channels (``pin_plan["tx"]``,
``adc_channels``), the cycles of one bit at a baud (``bit_cycles``) and the emulator's GPIOR0.
The firmware paints its free RAM at boot; at the end the harness reports the lowest byte the
stack reached (:func:`stack_bytes`).
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Iterator

from elftools.elf.elffile import ELFFile

from bvq.boards import Board
from bvq.codegen.telemetry import DEFAULT_BAUD
from bvq.errors import BvqError
from bvq.verify import tools
from bvq.verify.runners.simavr import SimavrBoard, SimavrRunner

class SoftUartRunner(SimavrRunner):
    kind = "simavr-softuart"
    runs_sketch = False  # the sketch check drives an Arduino sketch's pins

    @contextlib.contextmanager
    def serve(self, board: Board, elf: Path, work: Path, mv: tuple[int, int]) -> Iterator[str]:
        harness = tools.build_simavr_softuart(work / "simavr_softuart")
        with SoftUartBoard(harness, board, elf, work / "marks.txt", mv=mv, realtime=True) as b:
            yield b.port


def heap_start(elf: Path) -> int:
    """Where the firmware's paint starts: the data address after its static RAM."""
    with open(elf, "rb") as fh:
        symtab = ELFFile(fh).get_section_by_name(".symtab")
        found = symtab.get_symbol_by_name("__heap_start") if symtab is not None else None
    if not found:
        raise BvqError(f"{elf}: no __heap_start symbol (not an avr-gcc ELF)")
    return found[0]["st_value"] & 0xFFFF


class SoftUartBoard(SimavrBoard):
    """``with SoftUartBoard(harness, board, elf, log) as b: b.port`` is the pty the decoded TX
    bytes arrive on; ``mv`` None sweeps the Sharp inputs (a new pair every 50 ms, some at a rail);
    ``out`` also receives every decoded byte; ``seconds`` 0 runs until stopped."""

    def __init__(self, harness: Path, board: Board, elf: Path, log: Path, seconds: float = 0,
                 mv: tuple[int, int] | None = (1000, 1000), realtime: bool = False, baud: int = DEFAULT_BAUD,
                 out: Path | None = None):
        super().__init__(harness, board.emulator.mcu, elf, log, seconds, mv or (-1, 0), realtime)
        self.cmd += [str(board.bit_cycles(baud)), str(board.pin_plan["tx"][0]), *map(str, board.adc_channels),
                     hex(board.emulator.gpior[0]), hex(heap_start(elf)), str(out) if out is not None else "-"]


def summary(log: Path) -> dict[str, int]:
    """The harness's closing lines: bytes decoded, framing errors, the stack's lowest byte."""
    out = {"bytes": 0, "framing_errors": 0, "lowest": 0, "ramend": 0}
    for line in Path(log).read_text().splitlines():
        p = line.split()
        if p[0] == "b":
            out["bytes"] = int(p[1])
        elif p[0] == "f":
            out["framing_errors"] += 1
        elif p[0] == "s":
            out["lowest"], out["ramend"] = int(p[1]), int(p[2])
    return out


def stack_bytes(log: Path) -> int:
    """The stack's high-water mark: bytes from RAMEND down to the lowest one it changed."""
    s = summary(log)
    return s["ramend"] + 1 - s["lowest"]


RUNNERS = (SoftUartRunner(),)
