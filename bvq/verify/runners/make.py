"""make: a Makefile project (the Blue Pill's), built by its own Makefile."""

from __future__ import annotations

from pathlib import Path

from bvq.boards import Board
from bvq.verify import tools
from bvq.verify.runners.base import Builder


class MakeBuilder(Builder):
    kind = "make"

    def build(self, board: Board, export_dir: Path, name: str, work: Path) -> Path:
        tools.run(["make", "-C", export_dir], what=f"{board.name} make", timeout=300)
        return export_dir / board.elf_name(name)


BUILDERS = (MakeBuilder(),)
