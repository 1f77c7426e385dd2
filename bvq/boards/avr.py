"""Arduino boards on 8-bit AVRs: pin tables, their checks, the cycle-counting timer, the sketch.

A board module gives its pin table (transcribed from the Arduino AVR core's
``variants/*/pins_arduino.h``: pin -> (port letter, bit, timer channel or None)), its reserved
pins and the 16-bit timers that may count CPU cycles; everything else here is shared. Register
addresses are the ATmega data-space ones, the same on the ATmega328P and the ATmega2560 for
every port and timer both have.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields, replace
from typing import Any, Mapping

from bvq.boards.base import Board, BoardOptions

#: data-space addresses of the PORTx output registers
PORT_ADDR = {"A": 0x22, "B": 0x25, "C": 0x28, "D": 0x2B, "E": 0x2E, "F": 0x31, "G": 0x34,
             "H": 0x102, "J": 0x105, "K": 0x108, "L": 0x10B}
#: OCRnx low byte and TCCRnA addresses; analogWrite sets COMnx1 in TCCRnA to connect the pin
OCR_ADDR = {"0A": 0x47, "0B": 0x48, "1A": 0x88, "1B": 0x8A, "1C": 0x8C, "2A": 0xB3, "2B": 0xB4,
            "3A": 0x98, "3B": 0x9A, "3C": 0x9C, "4A": 0xA8, "4B": 0xAA, "4C": 0xAC,
            "5A": 0x128, "5B": 0x12A, "5C": 0x12C}
TCCRA_ADDR = {"0": 0x44, "1": 0x80, "2": 0xB0, "3": 0x90, "4": 0xA0, "5": 0x120}
COM1_BIT = {"A": 7, "B": 5, "C": 3}

#: vendor:arch:board[:option=value[,option=value...]], printed unquoted into sketch.yaml
FQBN = re.compile(r"[\w.-]+:[\w.-]+:[\w.-]+(:[\w.-]+=[\w.-]+(,[\w.-]+=[\w.-]+)*)?\Z", re.ASCII)

PinTable = Mapping[int, tuple[str, int, "str | None"]]

#: the Arduino AVR core a sketch.yaml profile pins (its latest release, 1.8.8) and the PlatformIO
#: platform a platformio.ini pins (platformio/platform-atmelavr 5.2.0)
ARDUINO_AVR_CORE = "arduino:avr (1.8.8)"
PIO_ATMELAVR = "platformio/atmelavr@5.2.0"
#: bvq flash on an Arduino: arduino-cli or PlatformIO if there, else bvq's build and avrdude
ARDUINO_UPLOADERS = ("arduino-cli", "platformio", "avrdude")


@dataclass(frozen=True)
class MotorPins:
    """TB6612FNG-style driver: PWM and two direction inputs per motor, optional standby.

    For an L298N use ENA/ENB as the PWM pins and IN1..IN4 as the direction pins, ``stby=-1``.
    """

    pwm_left: int
    pwm_right: int
    in1_left: int
    in2_left: int
    in1_right: int
    in2_right: int
    stby: int = -1  #: -1: no standby pin (L298N)

    def all(self) -> dict[str, int]:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        if self.stby < 0:
            del d["stby"]
        return d

    @property
    def direction(self) -> tuple[int, ...]:
        """The direction pins, then STBY if there is one (the order the simavr check reads)."""
        return (self.in1_left, self.in2_left, self.in1_right, self.in2_right) + ((self.stby,) if self.stby >= 0 else ())


@dataclass(frozen=True)
class EncoderPins:
    """Wheel encoders: channel A on an external-interrupt pin (both edges), channel B on any
    digital pin (read in the interrupt for the direction; unused by a single-channel encoder)."""

    enc_left_a: int
    enc_left_b: int
    enc_right_a: int
    enc_right_b: int

    def used(self, kind: str) -> dict[str, int]:
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        if kind == "single":
            del d["enc_left_b"], d["enc_right_b"]
        return d if kind != "none" else {}


ROLES = tuple(f.name for f in fields(MotorPins)) + tuple(f.name for f in fields(EncoderPins))


def _opt(role: str) -> str:
    """How a message names a pin role: the robot profile's key (an export option overrides it)."""
    return f"pins.{role}"


@dataclass(frozen=True)
class ArduinoAvrBoard(Board):
    """An Arduino sketch folder (``NAME/NAME.ino``) for an AVR board."""

    pins: PinTable = None  # type: ignore[assignment]
    reserved: Mapping[int, str] = None  # type: ignore[assignment]
    cycle_timers: tuple[str, ...] = ()  #: 16-bit timers that may count cycles, preferred first
    default_pins: MotorPins = None  # type: ignore[assignment]
    interrupts: Mapping[int, int] = None  # type: ignore[assignment]  #: pin -> external interrupt number
    default_encoders: EncoderPins = None  # type: ignore[assignment]
    serial: str = "Serial"  #: the UART the link uses (USB on pins 0/1)
    adc_vector: int = 0  #: the ADC conversion-complete interrupt's vector number (ADC_vect_num)

    def core_dir(self, name: str) -> str:
        return name + "/"

    def board_files(self, name: str, telemetry: bool) -> dict[str, str]:
        out = {f"{name}/{name}.ino": "arduino/sketch.ino.j2", f"{name}/sketch.yaml": "arduino/sketch.yaml.j2",
               f"{name}/platformio.ini": "arduino/platformio.ini.j2"}
        if telemetry:
            out[f"{name}/bvq_port_serial.cpp"] = "arduino/bvq_port_serial.cpp.j2"
        return out

    def elf_name(self, name: str) -> str:
        return f"{name}.ino.elf"

    def default_options(self) -> BoardOptions:
        return BoardOptions(pins=self.default_pins.all(), fqbn=self.build.fqbn)

    def pin_defaults(self, encoders: str) -> dict[str, int]:
        return {**self.default_pins.all(), **self.default_encoders.used(encoders)}

    def _split(self, options: BoardOptions) -> tuple[MotorPins, EncoderPins]:
        unknown = sorted(set(options.pins) - set(ROLES))
        if unknown:
            self.fail(f"unknown pin role {unknown[0]!r} (roles: {', '.join(ROLES)})")
        motor = {k: v for k, v in options.pins.items() if hasattr(self.default_pins, k)}
        if options.driver == "l298n":
            motor.setdefault("stby", -1)
        enc = {k: v for k, v in options.pins.items() if hasattr(self.default_encoders, k)}
        return replace(self.default_pins, **motor), replace(self.default_encoders, **enc)

    def motor_pins(self, options: BoardOptions) -> MotorPins:
        """The board's default pins with the options' roles replaced, checked."""
        motor, enc = self._split(options)
        return self.check_pins(motor, enc.used(options.encoders))

    def encoder_pins(self, options: BoardOptions) -> EncoderPins:
        motor, enc = self._split(options)
        self.check_pins(motor, enc.used(options.encoders))
        return enc

    def check_pins(self, pins: MotorPins, encoders: Mapping[str, int] | None = None) -> MotorPins:
        """Every pin exists, is free and can do its job; no pin twice; ``encoders``: role -> pin
        of the encoder inputs in use (channel A needs an external interrupt)."""
        if pins.stby < -1:
            self.fail(f"{_opt('stby')} {pins.stby}: a pin number, or -1 for none")
        used: dict[int, str] = {}
        for role, pin in {**pins.all(), **(encoders or {})}.items():
            if pin not in self.pins:
                self.fail(f"{_opt(role)} {pin}: no such pin (digital pins {min(self.pins)}..{max(self.pins)})")
            if pin in self.reserved:
                self.fail(f"{_opt(role)} {pin}: pin is taken by {self.reserved[pin]}")
            if role.startswith("pwm") and self.pins[pin][2] is None:
                self.fail(f"{_opt(role)} {pin}: not a PWM pin (PWM pins: {', '.join(map(str, self.pwm_pins()))})")
            if role.endswith("_a") and pin not in self.interrupts:
                self.fail(f"{_opt(role)} {pin}: encoder channel A needs an external-interrupt pin "
                          f"({', '.join(map(str, sorted(self.interrupts)))})")
            if pin in used:
                self.fail(f"pin {pin} given twice ({used[pin]} and {role})")
            used[pin] = role
        self.cycle_timer(pins)
        return pins

    def pwm_pins(self) -> list[int]:
        return sorted(p for p, v in self.pins.items() if v[2])

    def cycle_timer(self, pins: MotorPins) -> str:
        """A 16-bit timer neither motor PWM pin uses: the sketch runs it at clk/1 to count decide cycles."""
        busy = {self.pins[p][2][0] for p in (pins.pwm_left, pins.pwm_right)}
        free = [t for t in self.cycle_timers if t not in busy]
        if not free:
            taken = ", ".join(str(p) for p in self.timer_pins(self.cycle_timers[0]))
            self.fail(f"PWM on pins {taken} takes timer {self.cycle_timers[0]}, the only 16-bit timer, which "
                      f"counts decide cycles: put the motors on other PWM pins")
        return free[0]

    def timer_pins(self, timer: str) -> list[int]:
        """The PWM pins a timer drives (they lose analogWrite when it counts cycles)."""
        return sorted(p for p, (_, _, ch) in self.pins.items() if ch and ch[0] == timer)

    def pwm_registers(self, pin: int) -> dict[str, int]:
        """Addresses the simavr check reads to see what analogWrite did on ``pin``."""
        port, bit, timer = self.pins[pin]
        assert timer is not None
        return {"ocr": OCR_ADDR[timer], "tccra": TCCRA_ADDR[timer[0]], "com_bit": COM1_BIT[timer[1]],
                "port": PORT_ADDR[port], "bit": bit}

    def port_bit(self, pin: int) -> tuple[int, int]:
        port, bit, _ = self.pins[pin]
        return PORT_ADDR[port], bit

    def context(self, options: BoardOptions) -> dict[str, Any]:
        if options.encoders not in self.encoder_kinds:
            self.fail(f"{options.encoders} encoders are not supported (choose from {', '.join(self.encoder_kinds)})")
        pins = self.motor_pins(options)
        enc = self.encoder_pins(options)
        timer = self.cycle_timer(pins)
        fqbn = options.fqbn or self.build.fqbn
        if not isinstance(fqbn, str) or not FQBN.match(fqbn):
            self.fail(f"--fqbn {fqbn!r} is not a board name like {self.build.fqbn}")
        return {"pins": pins, "cycle_timer": timer, "cycle_timer_pins": self.timer_pins(timer), "fqbn": fqbn,
                "board_title": self.title, "serial": self.serial, "encoders": options.encoders,
                "enc_pins": enc, "enc_ints": {r: self.interrupts.get(p) for r, p in enc.used(options.encoders).items()},
                "enc_ports": {r: self.pins[p][:2] for r, p in enc.used(options.encoders).items()},
                "pin_ports": {r: self.pins[p][:2] for r, p in pins.all().items()},
                "pwm_timers": {r: self.pins[getattr(pins, r)][2] for r in ("pwm_left", "pwm_right")}}


def avr_core_flags(mcu: str, f_cpu_hz: int) -> tuple[str, ...]:
    return (f"-mmcu={mcu}", f"-DF_CPU={f_cpu_hz}UL", "-Os")
