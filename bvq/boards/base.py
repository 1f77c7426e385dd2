"""What a board is: the facts and recipes every other layer asks of it, and nothing else.

A :class:`Board` is data plus a few small methods that a board module overrides. Export,
verification, the footprint, firmware in the loop and the CLI read these fields instead of
comparing board names: a recipe (``Build``, ``Emulator``, ``CoreCompiler``) names the kind of
tool it needs, and the layer that runs tools keeps one runner per kind.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from bvq.errors import BvqError
from bvq.pipeline.targets import Target


@dataclass(frozen=True)
class Mcu:
    """The microcontroller: what the footprint and the emulators need to know."""

    name: str  #: the part, as avr-gcc's -mmcu or the datasheet names it ("atmega2560")
    flash_bytes: int  #: program flash the application may use (after any bootloader)
    ram_bytes: int  #: static RAM
    ram_base: int  #: ELF address from which a symbol lives in RAM (AVR data space: 0x800000)
    int_bytes: int  #: alignment of a 32-bit member in a struct (1 on AVR, 4 on Cortex-M)
    #: RAM the static data must leave free for the stack and its interrupts (the ATtiny85's is
    #: its measured high-water mark with a margin: docs/firmware.md)
    stack_reserve: int = 512


@dataclass(frozen=True)
class Build:
    """How the exported folder becomes an ELF: ``kind`` "arduino" (arduino-builder against
    Debian's AVR core, ``fqbn``) or "make" (the project's own Makefile)."""

    kind: str
    fqbn: str = ""
    tools: tuple[str, ...] = ()  #: executables the build needs (for a clear "not installed")


@dataclass(frozen=True)
class Emulator:
    """Where the built firmware runs without hardware: ``kind`` "simavr" (libsimavr, ``mcu``)
    or "qemu" (``machine``, from the project's ``make emu`` image)."""

    kind: str
    mcu: str = ""
    machine: str = ""
    package: str = ""  #: the Debian package to install when it is missing
    #: data-space addresses of GPIOR0..2, the simavr harnesses' mark, output and input bytes
    #: (the ATmegas'; an ATtiny has them at 0x31..0x33)
    gpior: tuple[int, int, int] = (0x3E, 0x4A, 0x4B)


@dataclass(frozen=True)
class CoreCompiler:
    """How the portable core is compiled for the bit-exact harness on this MCU: ``harness``
    "avr" (GPIOR vectors in simavr) or "arm-semihost" (files through QEMU's semihosting)."""

    cc: str
    flags: tuple[str, ...]
    harness: str


@dataclass(frozen=True)
class NvStore:
    """Where an online-learning board keeps its learner's table over a power cut: two slots
    (docs/online.md), written by the store's own C (``template``, ``bvq_nv.c``)."""

    what: str  #: for people and the C's comments ("EEPROM", "flash")
    template: str
    size: int  #: bytes the two slots may take
    stride: int = 0  #: slot 1's offset (0: right after slot 0)
    addr: int = 0  #: where the store starts in the address space (memory-mapped flash)
    rewrites: bool = True  #: a byte can be written again without erasing (EEPROM)


@dataclass(frozen=True)
class Upload:
    """How ``bvq flash`` puts a built firmware on the board: the uploaders it may use, preferred
    first (kinds of :mod:`bvq.boards.upload`), and the facts they need."""

    uploaders: tuple[str, ...]
    avrdude_part: str = ""  #: avrdude -p ("atmega2560")
    programmer: str = ""  #: avrdude -c: the bootloader's protocol ("wiring", "arduino") or an ISP
    baud: int = 0  #: the bootloader's baud rate (avrdude -b, stm32flash -b)
    port: bool = True  #: the programmer is on a serial port (False: USB, as a USBasp or an ST-Link)
    core: str = ""  #: the Arduino core, pinned, for sketch.yaml ("arduino:avr (1.8.8)")
    pio_platform: str = ""  #: the PlatformIO platform, pinned ("platformio/atmelavr@5.2.0")
    pio_board: str = ""  #: the PlatformIO board id ("megaatmega2560")
    flash_addr: int = 0  #: where the image goes in flash (st-flash)
    openocd_target: str = ""  #: OpenOCD's target config (target/NAME.cfg)
    #: avrdude's programmer writes the bare chip over ISP, no bootloader: it erases before it writes
    #: (no ``-D``), and it can write the fuses
    isp: bool = False
    #: (name, value) pairs an ISP flash writes before the image (avrdude ``-U NAME:w:0xVV:m``): the
    #: clock and brown-out the firmware needs
    fuses: tuple[tuple[str, int], ...] = ()


@dataclass(frozen=True)
class Board:
    """One board bvq can export for. Subclasses add pins and their own files."""

    name: str  #: the CLI and profile name ("arduino-mega")
    title: str  #: for people ("Arduino Mega 2560")
    #: ADC, PWM and clock: all the decision pipeline depends on (None: a bare core, which
    #: borrows another board's)
    target: Target | None
    mcu: Mcu | None = None  #: None: a bare C core with no MCU of its own
    build: Build | None = None
    emulator: Emulator | None = None
    core_cc: CoreCompiler | None = None
    #: tables must sit in flash (an 8-bit AVR copies ``const`` data to RAM unless PROGMEM)
    tables_in_flash: bool = False
    #: the firmware runs its own 20 ms loop (a bare core decides once per call)
    ticks: bool = True
    doc: str = ""
    #: the wheel-encoder kinds its firmware can count
    encoder_kinds: tuple[str, ...] = ("none",)
    #: its encoders count in hardware timers (no RAM counters, as the AVRs' interrupts keep)
    counts_in_timers: bool = False
    #: where an online-learning export keeps its table (None: nowhere, it cannot learn online)
    nv: NvStore | None = None
    #: an online-learning export's LUTs keep every so many knots whole and the steps as bytes
    #: (bvq.codegen.core.lut_context): 4 where a cycle is dear (an 8-bit AVR at 16 MHz)
    online_lut_every: int = 4
    #: how ``bvq flash`` uploads to it (None: it cannot)
    upload: Upload | None = None
    #: its firmware receives host frames (HIL, GOAL); False: a TX-only link that only talks
    hears_host: bool = True

    # ------------------------------------------------------------ what an export holds

    def core_dir(self, name: str) -> str:
        """Folder, inside the export, of the portable core, hooks and link files."""
        return ""

    def board_files(self, name: str, telemetry: bool) -> dict[str, str]:
        """``{output path: template}`` of the board's own files (sketch, main.c, Makefile)."""
        return {}

    def context(self, options: "BoardOptions") -> dict[str, Any]:
        """Template values of this board's options (pins, timers), checked: a bad option
        is a :class:`BvqError` naming the board."""
        if options.pins:
            raise BvqError(f"{self.name}: its pins are fixed, no pin options (got {', '.join(sorted(options.pins))})")
        if options.encoders not in self.encoder_kinds:
            raise BvqError(f"{self.name}: {options.encoders} encoders are not supported "
                           f"(choose from {', '.join(self.encoder_kinds)})")
        return {"encoders": options.encoders}

    def check_fit(self, pipeline, online: bool, telemetry) -> None:
        """Refuse, before anything is rendered, a policy (its ``pipeline``), an online-learning
        export or telemetry options (``TelemetryOptions`` or None) this board cannot hold."""

    def elf_name(self, name: str) -> str:
        """File name of the ELF the build leaves, relative to the build folder."""
        return f"{name}.elf"

    def default_options(self) -> "BoardOptions":
        return BoardOptions()

    def pin_defaults(self, encoders: str) -> dict[str, int]:
        """Role -> pin the board uses when the profile names none (empty: its pins are fixed)."""
        return {}

    def fail(self, msg: str) -> None:
        raise BvqError(f"{self.name}: {msg}")


@dataclass(frozen=True)
class BoardOptions:
    """What a user may set per export: pin numbers by role, the board name for a sketch, and
    the wheel encoders the firmware reads (the robot profile's ``encoders.kind``)."""

    pins: Mapping[str, int] = field(default_factory=dict)
    fqbn: str = ""  #: "" = the board's own
    encoders: str = "none"  #: "quadrature", "single" or "none"
    driver: str = "tb6612"  #: "l298n" has no standby input: a board with a STBY pin leaves it out
