"""arduino-builder: an exported sketch folder compiled against Debian's Arduino AVR core."""

from __future__ import annotations

from pathlib import Path

from bvq.boards import Board
from bvq.errors import BvqError
from bvq.verify import tools
from bvq.verify.runners.base import Builder

ARDUINO_HW = "/usr/share/arduino/hardware"
#: Debian's arduino-builder keeps the ctags recipe in its own platform.txt
BUILDER_SHARE = "/usr/share/arduino-builder"


class ArduinoBuilder(Builder):
    kind = "arduino"

    def build(self, board: Board, export_dir: Path, name: str, work: Path) -> Path:
        return build_sketch(export_dir / name, work, board.build.fqbn)


def build_sketch(sketch_dir: Path, build_dir: Path, fqbn: str) -> Path:
    """Compile an exported sketch folder with arduino-builder for ``fqbn``."""
    ino = sketch_dir / f"{sketch_dir.name}.ino"
    if not ino.is_file():
        raise BvqError(f"{sketch_dir}: no {ino.name} (not a sketch folder from bvq export)")
    build_dir.mkdir(parents=True, exist_ok=True)
    tools.run(["arduino-builder", "-compile", "-hardware", ARDUINO_HW, "-hardware", BUILDER_SHARE,
               "-tools", BUILDER_SHARE, "-fqbn", fqbn, "-build-path", build_dir,
               "-prefs", "compiler.cpp.extra_flags=-DDECIMAL_DIG=__DECIMAL_DIG__", ino],
              what="arduino-builder", timeout=300)
    elf = build_dir / f"{ino.name}.elf"
    if not elf.is_file():
        raise BvqError(f"arduino-builder produced no {elf.name}")
    return elf


BUILDERS = (ArduinoBuilder(),)
