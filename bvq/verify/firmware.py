"""Building any board's export (for verify, the footprint, HIL and emulate), by its recipe's
builder (:mod:`bvq.verify.runners`), and reading a symbol of the ELF it leaves."""

from __future__ import annotations

from pathlib import Path

from elftools.elf.elffile import ELFFile

from bvq.boards import Board
from bvq.errors import BvqError
from bvq.verify.runners import builder_for


def build(board: Board, export_dir: Path, name: str, work: Path) -> Path:
    """Build ``export_dir`` (a ``bvq export`` of ``board``) into an ELF, by the board's recipe."""
    return builder_for(board).build(board, export_dir, name, work)


def symbol(elf: Path, name: str) -> tuple[int, int]:
    """(address, size) of a symbol; LTO may add a ``.lto_priv.N`` suffix."""
    with open(elf, "rb") as fh:
        st = ELFFile(fh).get_section_by_name(".symtab")
        for s in st.iter_symbols():
            if s.name == name or s.name.startswith(name + "."):
                return s["st_value"], s["st_size"]
    raise BvqError(f"{elf.name}: no symbol {name}")
