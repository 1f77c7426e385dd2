"""Finding and running the cross toolchains; a missing tool is a clear, skippable condition."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path
from typing import Sequence

from bvq.boards import CoreCompiler
from bvq.errors import BvqError

HARNESS_DIR = Path(__file__).resolve().parent / "harness"

def which(tool: str) -> str | None:
    return shutil.which(tool)


def have_libsimavr() -> bool:
    return any(Path(d, "simavr", "sim_avr.h").is_file() for d in ("/usr/include", "/usr/local/include"))


def missing(*tools: str) -> list[str]:
    """Names of the given tools (``libsimavr`` for the headers) that are not installed."""
    out = []
    for t in tools:
        if t == "libsimavr":
            if not have_libsimavr():
                out.append("libsimavr-dev")
        elif which(t) is None:
            out.append(t)
    return out


def run(cmd: Sequence[str], cwd: str | os.PathLike | None = None, timeout: float = 600, what: str = "") -> subprocess.CompletedProcess:
    """Run a build or harness step; a failure becomes one BvqError with the tool's last words."""
    try:
        r = subprocess.run(list(map(str, cmd)), cwd=cwd, capture_output=True, timeout=timeout)
    except FileNotFoundError:
        raise BvqError(f"{what or cmd[0]}: {cmd[0]} is not installed") from None
    except subprocess.TimeoutExpired:
        raise BvqError(f"{what or cmd[0]}: timed out after {timeout:.0f} s") from None
    if r.returncode != 0:
        tail = (r.stderr or r.stdout).decode(errors="replace").strip().splitlines()[-12:]
        raise BvqError(f"{what or cmd[0]} failed (exit {r.returncode}): " + " | ".join(tail))
    return r


C_WARN = ["-std=c99", "-Wall", "-Wextra", "-Werror"]
#: the learner's harness (:mod:`bvq.verify.learncheck`) and its flags wherever it may be -pedantic
LEARN_HARNESS = HARNESS_DIR / "learn_main.c"
LEARN_FLAGS = [*C_WARN, "-pedantic"]


def core_sources(core_dir: Path) -> list[Path]:
    """The core's C files: ``bvq_policy.c``, and ``bvq_learn.c`` in an online-learning export."""
    return sorted(Path(core_dir).glob("*.c"))


def build_host_vectors(core_dir: Path, out: Path) -> Path:
    run(["gcc", "-O2", *C_WARN, "-I", core_dir, "-o", out, HARNESS_DIR / "vectors_main.c", *core_sources(core_dir)],
        what="host gcc build")
    return out


def build_avr_core(cc: CoreCompiler, core_dir: Path, out: Path) -> Path:
    """The core in the GPIOR harness (``harness = "avr"``), for simavr."""
    run([cc.cc, *cc.flags, *C_WARN, "-I", core_dir, "-o", out, HARNESS_DIR / "avr_main.c", *core_sources(core_dir)],
        what=f"{cc.cc} build")
    return out


def build_simavr_runner(out: Path) -> Path:
    run(["gcc", "-O2", "-o", out, HARNESS_DIR / "simavr_runner.c", "-lsimavr"], what="simavr runner build")
    return out


def build_simavr_sketch(out: Path) -> Path:
    """The sketch check's host program (:mod:`bvq.verify.sketch`)."""
    run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-o", out, HARNESS_DIR / "simavr_sketch.c", "-lsimavr"],
        what="simavr sketch harness build")
    return out


def build_simavr_pty(out: Path) -> Path:
    """The HIL board: a sketch in simavr with UART0 on a pty (:class:`bvq.verify.runners.simavr.SimavrBoard`)."""
    run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-I/usr/include/simavr", "-o", out, HARNESS_DIR / "simavr_pty.c",
         "-lsimavr", "-lsimavrparts", "-lutil", "-lpthread"], what="simavr pty harness build")
    return out


def build_simavr_softuart(out: Path) -> Path:
    """A firmware without a UART in simavr, its bit-banged TX decoded onto a pty
    (:class:`bvq.verify.runners.simavr_softuart.SoftUartBoard`)."""
    run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-o", out, HARNESS_DIR / "simavr_softuart.c", "-lsimavr",
         "-lutil"], what="simavr software-UART harness build")
    return out


def build_simavr_nv(out: Path) -> Path:
    """The power-loss harness (:mod:`bvq.verify.powerloss`): an online-learning sketch's EEPROM cut."""
    run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-o", out, HARNESS_DIR / "simavr_nv.c", "-lsimavr"],
        what="simavr EEPROM harness build")
    return out


def build_arm_vectors(cc: CoreCompiler, core_dir: Path, out: Path) -> Path:
    """The core in the vector harness with newlib's semihosting (``harness = "arm-semihost"``), for QEMU."""
    run([cc.cc, *cc.flags, *C_WARN, "-DBVQ_NO_GRID", "--specs=rdimon.specs", "-nostartfiles",
         "-T", HARNESS_DIR / "arm_qemu.ld", "-I", core_dir, "-o", out,
         HARNESS_DIR / "arm_start.c", HARNESS_DIR / "vectors_main.c", *core_sources(core_dir)],
        what=f"{cc.cc} build")
    return out
