"""Run the STM32 emulator image (``make emu``) in QEMU's ``stm32vldiscovery`` machine with
USART1 on a pseudo-terminal: the Blue Pill's telemetry port, on your desk.

The image is built with ``-DBVQ_EMULATOR`` (see the generated ``board.h``): QEMU models the
Cortex-M3 core, SysTick, the NVIC and the USARTs of an STM32F100, but no RCC, ADC or timers, and
its SRAM is 8 KB. So the emulator image skips the PLL start, replaces the ADC reads by a fixed
sweep, and puts the stack at 8 KB; TIM3 and GPIO writes go nowhere. Everything on the link
(bvq_link, the USART1 port, the HIL path, ``bvq_decide``) is the code that is flashed.

QEMU runs the guest's SysTick on the host's clock (no ``-icount``): about 50 ticks per wall
second on an idle machine, fewer when the host is busy; the firmware's own ``time_ms`` steps by
20 ms per tick (19 or 21 when a SysTick arrives late, without drifting). The DWT cycle counter reads 0 there, so ``decide_cycles`` is 0.
"""

from __future__ import annotations

import re
import subprocess
import time
from pathlib import Path

from bvq.errors import BvqError

_PTY = re.compile(r"char device redirected to (\S+)")


def qemu_command(machine: str, elf: Path, log: Path | None = None) -> list[str]:
    cmd = ["qemu-system-arm", "-M", machine, "-nographic", "-monitor", "none", "-serial", "pty",
           "-kernel", str(elf)]
    if log is not None:  # unmodelled-register writes (GPIO, TIM3), one line each
        cmd += ["-d", "unimp", "-D", str(log)]
    return cmd


class QemuBoard:
    """``with QemuBoard(machine, elf, out) as b: b.port`` is the pty of the emulated USART1.

    ``out`` receives QEMU's own stdout/stderr; ``unimp_log`` (optional) the register writes QEMU
    does not model, which is where the motor pins' writes can be seen. The process is stopped by
    its PID on exit."""

    def __init__(self, machine: str, elf: Path, out: Path, unimp_log: Path | None = None):
        self.cmd = qemu_command(machine, Path(elf), unimp_log)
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
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
