"""Host gcc: the core and the learner built for this machine and run as programs; the widest checks
(the whole 10-bit domain, 10^6 ticks) run here."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bvq.boards import Board
from bvq.verify import tools
from bvq.verify.runners.base import Run, Runner, no_cycles
from bvq.verify.vectors import sequence_file, vector_file


class HostRunner(Runner):
    kind = "host"
    tools = ("gcc",)

    def missing(self, board: Board | None = None) -> list[str]:
        return tools.missing(*self.tools)

    def where(self, board: Board | None = None) -> str:
        return "host gcc"

    def label(self, board: Board | None = None) -> str:
        return "host gcc"

    def program(self, board: Board | None, core: Path, work: Path) -> Path:
        return tools.build_host_vectors(core, work / f"vectors-{core.name}")

    def decisions(self, board: Board | None, program: Path, work: Path, v: np.ndarray) -> Run:
        return self._files(program, work / "vectors.in", work / "vectors.out", vector_file(v), "host harness")

    def ticks(self, board: Board | None, program: Path, work: Path, seq: np.ndarray) -> Run:
        return self._files(program, work / "seq.in", work / "seq.out", sequence_file(seq), "host tick harness")

    def learner(self, board: Board | None, src: Path, stream: bytes, work: Path) -> Run:
        exe = src / "learn"
        tools.run(["gcc", "-O2", *tools.LEARN_FLAGS, "-I", src, "-o", exe, tools.LEARN_HARNESS, src / "bvq_learn.c"],
                  what="host gcc build")
        return self._files(exe, src / "learn.in", src / "learn.out", stream, "host learner harness")

    @staticmethod
    def _files(exe: Path, fin: Path, fout: Path, stream: bytes, what: str) -> Run:
        fin.write_bytes(stream)
        tools.run([exe, fin, fout], what=what)
        return no_cycles(fout.read_bytes())


RUNNERS = (HostRunner(),)
