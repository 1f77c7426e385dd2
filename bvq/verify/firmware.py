"""Building any board's export (for verify, the footprint, HIL and emulate), by its recipe.

"""

from __future__ import annotations

from pathlib import Path

from elftools.elf.elffile import ELFFile

from bvq.boards import Board
from bvq.errors import BvqError
from bvq.verify import tools

ARDUINO_HW = "/usr/share/arduino/hardware"
#: Debian's arduino-builder keeps the ctags recipe in its own platform.txt
BUILDER_SHARE = "/usr/share/arduino-builder"


def build(board: Board, export_dir: Path, name: str, work: Path) -> Path:
    """Build ``export_dir`` (a ``bvq export`` of ``board``) into an ELF, by the board's recipe."""
    if board.build is None:
        raise BvqError(f"{board.name} has no build of its own")
    kind = board.build.kind
    if kind == "arduino":
        return build_sketch(export_dir / name, work, board.build.fqbn)
    if kind == "make":
        tools.run(["make", "-C", export_dir], what=f"{board.name} make", timeout=300)
        return export_dir / board.elf_name(name)
    raise BvqError(f"{board.name}: no builder for build kind {kind!r}")


def build_sketch(sketch_dir: Path, build_dir: Path, fqbn: str) -> Path:
    """Compile an exported sketch folder with arduino-builder against Debian's AVR core."""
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


def build_emulator_image(board: Board, export_dir: Path) -> Path:
    """``make -C export_dir emu``: the QEMU image of a Makefile project (``-DBVQ_EMULATOR``)."""
    if not (export_dir / "Makefile").is_file():
        raise BvqError(f"{export_dir}: no Makefile (not a {board.name} project from bvq export)")
    tools.run(["make", "-C", export_dir, "emu"], what=f"{board.name} make emu", timeout=300)
    elfs = sorted(export_dir.glob("*-qemu.elf"))
    if len(elfs) != 1:
        raise BvqError(f"{export_dir}: make emu left {len(elfs)} *-qemu.elf files")
    return elfs[0]


def symbol(elf: Path, name: str) -> tuple[int, int]:
    """(address, size) of a symbol; LTO may add a ``.lto_priv.N`` suffix."""
    with open(elf, "rb") as fh:
        st = ELFFile(fh).get_section_by_name(".symtab")
        for s in st.iter_symbols():
            if s.name == name or s.name.startswith(name + "."):
                return s["st_value"], s["st_size"]
    raise BvqError(f"{elf.name}: no symbol {name}")
