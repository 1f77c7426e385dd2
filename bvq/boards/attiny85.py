"""ATtiny85 (8 KB flash, 512 B RAM, 16 MHz from its PLL, no UART): the smallest chip people build
Braitenberg robots on. Bare avr-gcc and avr-libc (Debian ships no ATtiny Arduino core): a Makefile
project, ``src/main.c`` at register level.

Five of its six pins are usable (PB5 stays RESET, or the chip can no longer be programmed over
ISP), and every one has its job, so the pins are fixed::

    PB3 (pin 2) ADC3   left Sharp Vo       PB0 (pin 5) OC0A  left motor, forward only
    PB4 (pin 3) ADC2   right Sharp Vo      PB1 (pin 6) OC0B  right motor, forward only
    PB2 (pin 7)        telemetry TX (software UART, 8N1)

No pin is left for motor direction, wheel encoders or a receive line: the motors are driven
forward only (``Target.forward_only``: the tick drives a negative duty as 0, in the firmware, the
reference and the simulator alike), the odometry integrates the duties driven (open loop,
whatever encoders the robot profile names), and the link only talks, so HIL is refused
(``hears_host``).
docs/firmware.md ("ATtiny85") has the H-bridge pin plan, what forward-only costs a controller
that reverses, and the footprint.

For ``bvq flash``: its ``Upload`` facts are avrdude's part "t85" and an ISP programmer (a USBasp,
no serial port, no bootloader: ``isp``, so avrdude erases before it writes) and the fuses
(``-U lfuse:w:0xE1:m`` ...: the 16 MHz PLL clock, brown-out at 4.3 V) the firmware needs to run
at its clock, which an ISP flash writes with the image; the generated Makefile's ``fuses`` and
``flash`` targets use the same values.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from bvq.boards.avr import PIO_ATMELAVR, avr_core_flags
from bvq.boards.base import Board, BoardOptions, Build, CoreCompiler, Emulator, Mcu, Upload
from bvq.errors import BvqError
from bvq.pipeline.actions import ACTION_SETS
from bvq.pipeline.targets import Target

F_CPU = 16_000_000
#: the int8 table's flash (rows x actions bytes): what the 8 KB leave beside the firmware's code
#: and its other tables with telemetry, less the 5 % headroom; the largest table of a forward
#: pipeline (160 x 6, 960 B) fits (tests/boards/test_attiny85.py builds it; docs/firmware.md)
TABLE_LIMIT = 1024
#: the bit-banged TX's cycles per bit: its delay loop counts 3 cycles a turn in one byte
#: (9 cycles of shifting and writing besides); the line's rate within 1 % of the baud asked
BIT_CYCLES = (9 + 3, 9 + 3 * 255 + 2)
#: RAM the static data must leave for the stack: the painted stack's high-water mark measured in
#: simavr, 193 B (tests/boards/test_attiny85.py; bvq_link_telemetry's frame buffers take 134 B of
#: it, gcc -fstack-usage), and a third more
STACK_RESERVE = 256


@dataclass(frozen=True)
class Attiny85Board(Board):
    """A Makefile project: ``src/`` holds the core and ``main.c``, the register-level board code."""

    #: role -> (port B bit, DIP-8 pin): fixed, every usable pin has its job
    pin_plan: Mapping[str, tuple[int, int]] = field(default_factory=dict)
    adc_channels: tuple[int, int] = (3, 2)  #: left, right Sharp: ADC3 (PB3), ADC2 (PB4)

    def core_dir(self, name: str) -> str:
        return "src/"

    def board_files(self, name: str, telemetry: bool) -> dict[str, str]:
        out = {"src/main.c": "attiny85/main.c.j2", "Makefile": "attiny85/Makefile.j2",
               "README.md": "attiny85/README.md.j2", "platformio.ini": "attiny85/platformio.ini.j2"}
        if telemetry:
            out["src/bvq_soft_tx.h"] = "attiny85/bvq_soft_tx.h.j2"
        return out

    def context(self, options: BoardOptions) -> dict[str, Any]:
        ctx = super().context(options)
        return {**ctx, "board_title": self.title, "plan": self.pin_plan, "adc_channels": self.adc_channels,
                "f_cpu": self.target.f_cpu_hz, "mcu": self.mcu.name, "avrdude_part": self.upload.avrdude_part,
                "programmer": self.upload.programmer, "fuses": dict(self.upload.fuses)}

    def check_fit(self, pipeline, online: bool, telemetry) -> None:
        n = pipeline.n_states * pipeline.n_actions
        if online:
            self.fail(f"online learning does not fit: its int16 table alone is {2 * n} B of RAM "
                      f"({pipeline.n_states} x {pipeline.n_actions} entries), and the ATtiny85's "
                      f"{self.mcu.ram_bytes} B hold only the frozen controller, the telemetry and a "
                      f"{self.mcu.stack_reserve} B stack: export without --online-learning")
        back = [a for a in pipeline.actions.actions if min(a.left, a.right) < 0]
        if back:
            forward = [k for k, v in ACTION_SETS.items() if all(min(a.left, a.right) >= 0 for a in v.actions)]
            self.fail(f"drives forward only (no pin is left for motor direction): action set "
                      f"{pipeline.actions.name} reverses ({back[0].name} {back[0].left:g}, {back[0].right:g}); "
                      f"train with a forward one ({', '.join(forward)})")
        if n > TABLE_LIMIT:
            self.fail(f"a {pipeline.n_states} x {pipeline.n_actions} int8 table is {n} B of flash, over the "
                      f"{TABLE_LIMIT} B the ATtiny85's {self.mcu.flash_bytes} B leave it beside the firmware")
        if telemetry is not None:
            self.bit_cycles(telemetry.baud)

    def bit_cycles(self, baud: int) -> int:
        """CPU cycles per bit of the software UART at ``baud``, or a refusal naming the range."""
        f = self.target.f_cpu_hz
        lo, hi = (-(-f // BIT_CYCLES[1]), f // BIT_CYCLES[0])
        cpb = (f + baud // 2) // baud if baud > 0 else 0
        if not BIT_CYCLES[0] <= cpb <= BIT_CYCLES[1] or abs(f / cpb - baud) > baud / 100:
            raise BvqError(f"{self.name}: telemetry at {baud} baud: the software UART sends {lo}..{hi} baud "
                           f"at {f // 1_000_000} MHz (115200 by default)")
        return cpb


BOARD = Attiny85Board(
    name="attiny85",
    title="ATtiny85",
    # the 10-bit ADC on VCC = 5 V (the Sharps need 5 V), Timer0's 8-bit PWM, 16 MHz (PLL)
    target=Target("attiny85", adc_bits=10, vref_mv=5000, pwm_max=255, f_cpu_hz=F_CPU, forward_only=True),
    mcu=Mcu("attiny85", flash_bytes=8192, ram_bytes=512, ram_base=0x800000, int_bytes=1,
            stack_reserve=STACK_RESERVE),
    build=Build("make", tools=("avr-gcc", "avr-objcopy", "make")),
    emulator=Emulator("simavr-softuart", mcu="attiny85", package="simavr libsimavr-dev", gpior=(0x31, 0x32, 0x33)),
    core_cc=CoreCompiler("avr-gcc", avr_core_flags("attiny85", F_CPU), harness="avr"),
    tables_in_flash=True,
    doc="8 KB flash, 512 B RAM; forward-only motors on PB0/PB1, Sharps on PB3/PB4, TX-only telemetry on PB2",
    encoder_kinds=("none",),
    hears_host=False,
    pin_plan={"pwm_left": (0, 5), "pwm_right": (1, 6), "tx": (2, 7), "sharp_left": (3, 2), "sharp_right": (4, 3)},
    # fuses: low 0xE1, the 16 MHz PLL clock (CKSEL 0001), CKDIV8 off; high 0xDC, SPI programming on,
    # RESET kept, brown-out at 4.3 V (the Sharps need 4.5 V); extended 0xFF, no self-programming
    upload=Upload(("avrdude",), avrdude_part="t85", programmer="usbasp", port=False, isp=True,
                  fuses=(("lfuse", 0xE1), ("hfuse", 0xDC), ("efuse", 0xFF)), pio_platform=PIO_ATMELAVR,
                  pio_board="attiny85"),
)

BOARDS = (BOARD,)
