"""Build the generated Mega sketch (arduino-builder, as DESIGN.md says) and the simavr pty
harness, into a cache folder keyed by content so repeated runs do not rebuild; and the STM32
project's QEMU image with its own Makefile (``make emu``)."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
from pathlib import Path

from bvq.errors import BvqError

HARNESS = Path(__file__).resolve().parent / "harness" / "simavr_pty.c"
ARDUINO_HW = "/usr/share/arduino/hardware"
BUILDER_TOOLS = "/usr/share/arduino-builder"
FQBN = "arduino:avr:mega:cpu=atmega2560"


def _run(cmd: list[str], what: str, cwd: Path | None = None) -> None:
    exe = shutil.which(cmd[0])
    if exe is None:
        raise BvqError(f"{cmd[0]} is not installed (needed for {what})")
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=600)
    if r.returncode:
        tail = (r.stderr or r.stdout).strip().splitlines()[-15:]
        raise BvqError(f"{what} failed: " + " | ".join(tail))


def _digest(paths: list[Path]) -> str:
    h = hashlib.sha256()
    for p in sorted(paths):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def build_sketch(sketch_dir: str | Path, build_root: str | Path) -> Path:
    """Compile ``sketch_dir/<name>.ino`` with arduino-builder; returns the ELF."""
    sketch_dir = Path(sketch_dir)
    ino = sketch_dir / (sketch_dir.name + ".ino")
    if not ino.is_file():
        raise BvqError(f"{sketch_dir}: no {ino.name} (not a sketch folder from bvq export)")
    srcs = [p for p in sketch_dir.iterdir() if p.is_file() and p.suffix in (".ino", ".c", ".cpp", ".h")]
    out = Path(build_root) / f"mega-{_digest(srcs)}"
    elf = out / (ino.name + ".elf")
    if elf.is_file():
        return elf
    out.mkdir(parents=True, exist_ok=True)
    _run(["arduino-builder", "-compile", "-hardware", ARDUINO_HW, "-hardware", BUILDER_TOOLS,
          "-tools", BUILDER_TOOLS, "-fqbn", FQBN, "-build-path", str(out),
          "-prefs", "compiler.cpp.extra_flags=-DDECIMAL_DIG=__DECIMAL_DIG__", str(ino)], "building the Mega sketch")
    if not elf.is_file():
        raise BvqError(f"arduino-builder wrote no {elf.name}")
    return elf


def build_simavr_pty(build_root: str | Path) -> Path:
    out = Path(build_root) / f"simavr_pty-{_digest([HARNESS])}"
    if out.is_file():
        return out
    Path(build_root).mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    _run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-I/usr/include/simavr", "-o", str(tmp), str(HARNESS),
          "-lsimavr", "-lsimavrparts", "-lutil", "-lpthread"], "building the simavr pty harness")
    tmp.replace(out)
    return out


def build_stm32_emu(project_dir: str | Path) -> Path:
    """``make -C project_dir emu``: the QEMU stm32vldiscovery image (``-DBVQ_EMULATOR``)."""
    project_dir = Path(project_dir)
    if not (project_dir / "Makefile").is_file():
        raise BvqError(f"{project_dir}: no Makefile (not an STM32 project from bvq export)")
    _run(["make", "-C", str(project_dir), "emu"], "building the STM32 emulator image")
    elfs = sorted(project_dir.glob("*-qemu.elf"))
    if len(elfs) != 1:
        raise BvqError(f"{project_dir}: make emu left {len(elfs)} *-qemu.elf files")
    return elfs[0]
