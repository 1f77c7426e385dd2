"""QEMU: the Cortex-M boards' execution kind. The core in the vector harness with newlib's
semihosting (files in, files out; ``harness/arm_start.c``), and the Makefile project's ``make emu``
image with USART1 on a pseudo-terminal.

The image is built with ``-DBVQ_EMULATOR`` (see the generated ``board.h``): QEMU models the
Cortex-M3 core, SysTick, the NVIC and the USARTs of an STM32F100, but no RCC, ADC or timers, and
its SRAM is 8 KB. So the emulator image skips the PLL start, replaces the ADC reads by a fixed
sweep, and puts the stack at 8 KB; TIM3 and GPIO writes go nowhere. Everything on the link
(bvq_link, the USART1 port, the HIL path, ``bvq_decide``) is the code that is flashed.

QEMU runs the guest's SysTick on the host's clock (no ``-icount``): about 50 ticks per wall
second on an idle machine, fewer when the host is busy; the firmware's own ``time_ms`` steps by
20 ms per tick (19 or 21 when a SysTick arrives late, without drifting). The DWT cycle counter
reads 0 there, so ``decide_cycles`` is 0.
"""

from __future__ import annotations

import contextlib
import re
import subprocess
import time
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from bvq.boards import Board
from bvq.errors import BvqError
from bvq.verify import tools
from bvq.verify.runners.base import Run, Runner, no_cycles, stop
from bvq.verify.vectors import sequence_file, vector_file

_PTY = re.compile(r"char device redirected to (\S+)")
#: functions whose executed instructions make up one bvq_decide() call on the Cortex-M3
DECIDE_FUNCS = ("bvq_decide", "bvq_mm", "bvq_adc_to_mm")
#: the last vectors of a decision run whose instructions are counted
LATENCY_VECTORS = 200


class QemuRunner(Runner):
    kind = "qemu"
    tools = ("qemu-system-arm",)

    def where(self, board: Board) -> str:
        return f"qemu {board.emulator.machine}"

    def program(self, board: Board, core: Path, work: Path) -> Path:
        return tools.build_arm_vectors(board.core_cc, core, work / "arm_vectors.elf")

    def decisions(self, board: Board, program: Path, work: Path, v: np.ndarray) -> Run:
        return self._run(board, program, work, vector_file(v))

    def ticks(self, board: Board, program: Path, work: Path, seq: np.ndarray) -> Run:
        return self._run(board, program, work, sequence_file(seq))

    def learner(self, board: Board, src: Path, stream: bytes, work: Path) -> Run:
        cc, elf = board.core_cc, src / "learn.elf"
        # arm_start.c's vector table casts a data address to a function pointer: not -pedantic
        tools.run([cc.cc, *cc.flags, *tools.C_WARN, "--specs=rdimon.specs", "-nostartfiles",
                   "-T", tools.HARNESS_DIR / "arm_qemu.ld", "-I", src, "-o", elf, tools.HARNESS_DIR / "arm_start.c",
                   tools.LEARN_HARNESS, src / "bvq_learn.c"], what=f"{cc.cc} build")
        return self._run(board, elf, src, stream)

    @staticmethod
    def _run(board: Board, elf: Path, work: Path, stream: bytes) -> Run:
        (work / "vin.bin").write_bytes(stream)
        (work / "vout.bin").unlink(missing_ok=True)
        tools.run(semihost_cmd(board.emulator.machine, elf), cwd=work, what="qemu-system-arm run", timeout=900)
        return no_cycles((work / "vout.bin").read_bytes())

    def latency(self, board: Board, program: Path, work: Path, v: np.ndarray) -> tuple[dict, str]:
        """Instructions per bvq_decide(): qemu runs one instruction per block (-singlestep) and logs
        each with its symbol (-d exec,nochain); we count the lines inside the decide functions."""
        v = v[-LATENCY_VECTORS:]
        (work / "vin.bin").write_bytes(vector_file(v))
        log = work / "qemu-exec.log"
        tools.run(semihost_cmd(board.emulator.machine, program, ["-singlestep", "-d", "exec,nochain", "-D", str(log)]),
                  cwd=work, what="qemu instruction trace", timeout=600)
        count = 0
        with open(log, errors="replace") as fh:
            for line in fh:
                if line.startswith("Trace") and line.rstrip().rsplit(" ", 1)[-1] in DECIDE_FUNCS:
                    count += 1
        log.unlink()
        n, per = len(v), count / len(v)
        return ({"decide_instructions_mean": per, "latency_vectors": n},
                f"; bvq_decide {per:.1f} instructions (mean of {n} calls, qemu -singlestep exec trace)")

    def image(self, board: Board, export_dir: Path, name: str) -> Path:
        """``make -C export_dir emu``: the QEMU image of a Makefile project (``-DBVQ_EMULATOR``)."""
        if not (export_dir / "Makefile").is_file():
            raise BvqError(f"{export_dir}: no Makefile (not a {board.name} project from bvq export)")
        tools.run(["make", "-C", export_dir, "emu"], what=f"{board.name} make emu", timeout=300)
        elfs = sorted(export_dir.glob("*-qemu.elf"))
        if len(elfs) != 1:
            raise BvqError(f"{export_dir}: make emu left {len(elfs)} *-qemu.elf files")
        return elfs[0]

    @contextlib.contextmanager
    def serve(self, board: Board, elf: Path, work: Path, mv: tuple[int, int]) -> Iterator[str]:
        with QemuBoard(board.emulator.machine, elf, work / "qemu.out") as q:
            yield q.port


def semihost_cmd(machine: str, elf: Path, extra: Sequence[str] = ()) -> list[str]:
    """A harness run: files through semihosting, no serial port."""
    return ["qemu-system-arm", "-M", machine, "-nographic", "-monitor", "none", "-serial", "null",
            "-semihosting-config", "enable=on,target=native", *extra, "-kernel", str(elf)]


def pty_cmd(machine: str, elf: Path, log: Path | None = None, preload: tuple[Path, int] | None = None) -> list[str]:
    """A firmware run: USART1 on a pty; ``log`` receives the unmodelled-register writes (GPIO, TIM3);
    ``preload`` (file, address): the file's bytes put at that address before the CPU starts (QEMU's
    generic loader; into flash, as if the firmware had written them there before)."""
    cmd = ["qemu-system-arm", "-M", machine, "-nographic", "-monitor", "none", "-serial", "pty",
           "-kernel", str(elf)]
    if log is not None:
        cmd += ["-d", "unimp", "-D", str(log)]
    if preload is not None:
        cmd += ["-device", f"loader,file={preload[0]},addr={preload[1]:#x},force-raw=on"]
    return cmd


class QemuBoard:
    """``with QemuBoard(machine, elf, out) as b: b.port`` is the pty of the emulated USART1.

    ``out`` receives QEMU's own stdout/stderr; ``unimp_log`` (optional) the register writes QEMU
    does not model, which is where the motor pins' writes can be seen; ``preload`` as
    :func:`pty_cmd`'s. The process is stopped by its PID on exit."""

    def __init__(self, machine: str, elf: Path, out: Path, unimp_log: Path | None = None,
                 preload: tuple[Path, int] | None = None):
        self.cmd = pty_cmd(machine, Path(elf), unimp_log, preload)
        self.out = Path(out)
        self.proc: subprocess.Popen | None = None
        self.port = ""

    def __enter__(self) -> "QemuBoard":
        with open(self.out, "wb") as fh:
            try:
                self.proc = subprocess.Popen(self.cmd, stdin=subprocess.DEVNULL, stdout=fh, stderr=subprocess.STDOUT)
            except FileNotFoundError:
                raise BvqError("qemu-system-arm is not installed (Debian: qemu-system-arm)") from None
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            m = _PTY.search(self.out.read_text(errors="replace"))
            if m:
                self.port = m.group(1)
                return self
            if self.proc.poll() is not None:
                break
            time.sleep(0.02)
        text = self.out.read_text(errors="replace").strip()
        self.__exit__(None, None, None)
        raise BvqError("QEMU did not report its pty" + (f": {text.splitlines()[-1]}" if text else ""))

    def __exit__(self, *exc) -> None:
        stop(self.proc)


RUNNERS = (QemuRunner(),)
