"""How a built firmware reaches a board (``bvq flash``): one :class:`Uploader` per tool, and the
command lines each runs with a board's :class:`~bvq.boards.base.Upload` facts.

A board lists the uploaders it can use, preferred first (``Upload.uploaders``); ``bvq flash``
takes the first whose tools are installed. Two kinds compile the export themselves (arduino-cli
with the sketch's pinned profile, PlatformIO with its pinned environment); the others upload an
image that bvq builds with the board's own recipe (arduino-builder or make). This module only
builds command lines: running them is the CLI's.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from bvq.boards.base import Board
from bvq.errors import BvqError


class Job(NamedTuple):
    """What one upload works on: the export's folder, the folder its build tool reads (the sketch
    folder, or the project), the image bvq built (None for a tool that builds), the port."""

    export_dir: Path
    project_dir: Path
    image: Path | None
    port: str


@dataclass(frozen=True)
class Uploader:
    kind: str  #: the name ``bvq flash --with`` takes and the report says
    tools: tuple[str, ...]  #: executables it needs (a board it builds for adds its build's tools)
    install: str  #: what to install when it is missing
    builds: bool = False  #: it compiles the export itself; else bvq builds the image first
    image: str = ""  #: the image it writes: "hex", "bin" or "elf", beside the built ELF
    uses_port: bool = True  #: it talks to the board over ``--port`` (an ST-Link is USB: no port)
    project_file: str = ""  #: the file of the export it reads ("": bvq's own build, the export's top)

    def needs_port(self, board: Board) -> bool:
        """Whether ``--port`` is the board's: avrdude's programmer may be a USB one (a USBasp)."""
        return self.uses_port and (self.kind != "avrdude" or board.upload is None or board.upload.port)

    def fuses(self, board: Board) -> tuple[tuple[str, int], ...]:
        """The fuses this uploader writes with the image: an ISP programmer's (avrdude) only; a
        bootloader cannot write them."""
        up = board.upload
        return up.fuses if self.kind == "avrdude" and up is not None and up.isp else ()

    def commands(self, board: Board, job: Job) -> list[list[str]]:
        """The command lines that put ``job`` on ``board``, in order."""
        up = board.upload
        if up is None:
            raise BvqError(f"{board.name} has no upload facts: bvq flash cannot write it")
        k = self.kind
        if k == "arduino-cli":
            return [["arduino-cli", "compile", "--profile", board.name, "--upload", "--port", job.port,
                     str(job.project_dir)]]
        if k == "platformio":
            return [["pio", "run", "-d", str(job.project_dir), "-e", board.name, "-t", "upload",
                     "--upload-port", job.port]]
        if k == "avrdude":
            port = ["-P", job.port, "-b", str(up.baud)] if up.port else []
            # a bootloader must survive the write: no chip erase (-D); an ISP programmer writes a
            # bare chip: erase it (-e), write the fuses, then the image
            fuses = [a for name, v in self.fuses(board) for a in ("-U", f"{name}:w:0x{v:02X}:m")]
            erase = ["-e", *fuses] if up.isp else ["-D"]
            return [["avrdude", "-p", up.avrdude_part, "-c", up.programmer, *port, *erase,
                     "-U", f"flash:w:{job.image}:i"]]
        if k == "st-flash":
            return [["st-flash", "--reset", "write", str(job.image), hex(up.flash_addr)]]
        if k == "openocd":
            return [["openocd", "-f", "interface/stlink.cfg", "-f", f"target/{up.openocd_target}.cfg",
                     "-c", f"program {job.image} verify reset exit"]]
        if k == "stm32flash":
            return [["stm32flash", "-b", str(up.baud), "-w", str(job.image), "-v", "-g", "0x0", job.port]]
        raise BvqError(f"no command line for uploader {k!r}")


#: every uploader bvq knows, by kind
UPLOADERS: dict[str, Uploader] = {u.kind: u for u in (
    Uploader("arduino-cli", ("arduino-cli",), "arduino-cli (a release binary from arduino.github.io/arduino-cli)",
             builds=True, project_file="sketch.yaml"),
    Uploader("platformio", ("pio",), "PlatformIO (pip install platformio)", builds=True,
             project_file="platformio.ini"),
    Uploader("avrdude", ("avrdude",), "avrdude (Debian: apt-get install avrdude)", image="hex"),
    Uploader("st-flash", ("st-flash",), "st-flash (Debian: apt-get install stlink-tools)", image="bin",
             uses_port=False),
    Uploader("openocd", ("openocd",), "OpenOCD (Debian: apt-get install openocd)", image="elf", uses_port=False),
    Uploader("stm32flash", ("stm32flash",), "stm32flash (Debian: apt-get install stm32flash; BOOT0 = 1 and a "
             "reset before it, for the ROM's serial bootloader)", image="bin"),
)}


def uploaders_of(board: Board) -> list[Uploader]:
    """The board's uploaders, preferred first; a board without upload facts is an error."""
    if board.upload is None:
        raise BvqError(f"{board.name} has no upload facts: bvq flash cannot write it")
    unknown = [k for k in board.upload.uploaders if k not in UPLOADERS]
    if unknown:
        raise BvqError(f"{board.name}: unknown uploader {unknown[0]!r} (bvq knows {', '.join(UPLOADERS)})")
    return [UPLOADERS[k] for k in board.upload.uploaders]


def needs(board: Board, up: Uploader) -> tuple[str, ...]:
    """What an uploader needs on this machine: its own tools, and the board's build tools when
    bvq builds the image."""
    return up.tools + (() if up.builds or board.build is None else board.build.tools)


def missing(board: Board, up: Uploader) -> list[str]:
    return [t for t in needs(board, up) if shutil.which(t) is None]


def choose(board: Board, use: str | None = None) -> Uploader:
    """The uploader: ``use`` if given (it must be one of the board's, and installed), else the
    first of the board's with everything it needs here; none is one line naming what to install."""
    mine = uploaders_of(board)
    if use is not None:
        if use not in board.upload.uploaders:
            raise BvqError(f"--with {use}: the {board.title} uploads with {', '.join(u.kind for u in mine)}")
        mine = [UPLOADERS[use]]
    for u in mine:
        if not missing(board, u):
            return u
    if use is not None:
        raise BvqError(f"--with {use} needs {', '.join(missing(board, mine[0]))}: install {mine[0].install}")
    raise BvqError(f"no uploader for the {board.title} is installed: install one of "
                   + "; ".join(u.install for u in mine))


def project_dir(board: Board, up: Uploader, name: str) -> str:
    """The folder of an export (named ``name``) that the uploader's tool reads: the one holding its
    project file (the sketch folder, the Makefile project), else the export's top."""
    for rel in board.board_files(name, True):
        if up.project_file and Path(rel).name == up.project_file:
            return str(Path(rel).parent)
    return "."
