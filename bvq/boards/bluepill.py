"""STM32F103C8 "Blue Pill" (Cortex-M3, 72 MHz, 64 KB flash, 20 KB RAM): bare metal, no vendor library.

Its pins are fixed by the generated ``board.h`` (PA0/PA1 Sharps, TIM3 PWM on PA6/PA7, PB12-15
direction, PB1 STBY, USART1 on PA9/PA10). Without hardware the ``make emu`` image runs in QEMU's
``stm32vldiscovery`` machine (an STM32F100: no ADC, RCC or timer model, 8 KB of RAM).
"""

from __future__ import annotations

from bvq.boards.base import Board, Build, CoreCompiler, Emulator, Mcu, NvStore, Upload
from bvq.pipeline.targets import Target


class BluePill(Board):
    """A Makefile project: ``src/`` holds the core, ``main.c`` the register-level board code."""

    def core_dir(self, name: str) -> str:
        return "src/"

    def board_files(self, name: str, telemetry: bool) -> dict[str, str]:
        out = {"src/main.c": "stm32/main.c.j2", "src/board.h": "stm32/board.h.j2", "src/startup.c": "stm32/startup.c.j2",
               "stm32f103c8.ld": "stm32/stm32f103c8.ld.j2", "Makefile": "stm32/Makefile.j2",
               "README.md": "stm32/README.md.j2", "platformio.ini": "stm32/platformio.ini.j2"}
        if telemetry:
            out["src/bvq_port_usart1.h"] = "stm32/bvq_port_usart1.h.j2"
            out["src/bvq_port_usart1.c"] = "stm32/bvq_port_usart1.c.j2"
        return out


BOARD = BluePill(
    name="stm32f103",
    title="STM32F103 Blue Pill",
    # 12-bit ADC on 3.3 V; TIM3 PWM with 1000 steps; 72 MHz.
    target=Target("stm32f103", adc_bits=12, vref_mv=3300, pwm_max=1000, f_cpu_hz=72_000_000, mul_bits=32),
    mcu=Mcu("stm32f103c8", flash_bytes=65_536, ram_bytes=20_480, ram_base=0x20000000, int_bytes=4),
    build=Build("make", tools=("arm-none-eabi-gcc", "make")),
    emulator=Emulator("qemu", machine="stm32vldiscovery", package="qemu-system-arm"),
    core_cc=CoreCompiler("arm-none-eabi-gcc", ("-mcpu=cortex-m3", "-mthumb", "-Os"), harness="arm-semihost"),
    doc="register-level Makefile project, fixed pins (board.h), USART1 telemetry",
    # encoder mode on TIM4 (PB6/PB7) and TIM2 remapped (PA15/PB3) counts a quadrature pair only
    encoder_kinds=("quadrature", "none"),
    counts_in_timers=True,
    online_lut_every=8,  # a 72 MHz Cortex-M3 has the cycles, not the bytes, for a calibrated pair
    # the last two 1 KB pages of the 64 KB flash (10,000 erase cycles a page)
    nv=NvStore("flash", "stm32/bvq_nv.c.j2", size=2048, stride=1024, addr=0x0800F800, rewrites=False),
    # an ST-Link (st-flash or OpenOCD), else the ROM's serial bootloader (BOOT0 = 1) on USART1;
    # PlatformIO's platform pinned to platformio/platform-ststm32 19.6.0
    upload=Upload(("st-flash", "openocd", "stm32flash"), baud=115200,
                  pio_platform="platformio/ststm32@19.6.0", pio_board="bluepill_f103c8", flash_addr=0x08000000,
                  openocd_target="stm32f1x"),
)

BOARDS = (BOARD,)
