"""Arduino Mega 2560 pins: which are PWM, and where their registers live (for the simavr check).

Transcribed from the Arduino AVR core's ``variants/mega/pins_arduino.h``:
pin -> (port letter, bit, timer channel or None).
"""

from __future__ import annotations

from dataclasses import dataclass

from bvq.errors import BvqError

PINS: dict[int, tuple[str, int, str | None]] = {
    0: ("E", 0, None),
    1: ("E", 1, None),
    2: ("E", 4, '3B'),
    3: ("E", 5, '3C'),
    4: ("G", 5, '0B'),
    5: ("E", 3, '3A'),
    6: ("H", 3, '4A'),
    7: ("H", 4, '4B'),
    8: ("H", 5, '4C'),
    9: ("H", 6, '2B'),
    10: ("B", 4, '2A'),
    11: ("B", 5, '1A'),
    12: ("B", 6, '1B'),
    13: ("B", 7, '0A'),
    14: ("J", 1, None),
    15: ("J", 0, None),
    16: ("H", 1, None),
    17: ("H", 0, None),
    18: ("D", 3, None),
    19: ("D", 2, None),
    20: ("D", 1, None),
    21: ("D", 0, None),
    22: ("A", 0, None),
    23: ("A", 1, None),
    24: ("A", 2, None),
    25: ("A", 3, None),
    26: ("A", 4, None),
    27: ("A", 5, None),
    28: ("A", 6, None),
    29: ("A", 7, None),
    30: ("C", 7, None),
    31: ("C", 6, None),
    32: ("C", 5, None),
    33: ("C", 4, None),
    34: ("C", 3, None),
    35: ("C", 2, None),
    36: ("C", 1, None),
    37: ("C", 0, None),
    38: ("D", 7, None),
    39: ("G", 2, None),
    40: ("G", 1, None),
    41: ("G", 0, None),
    42: ("L", 7, None),
    43: ("L", 6, None),
    44: ("L", 5, '5C'),
    45: ("L", 4, '5B'),
    46: ("L", 3, '5A'),
    47: ("L", 2, None),
    48: ("L", 1, None),
    49: ("L", 0, None),
    50: ("B", 3, None),
    51: ("B", 2, None),
    52: ("B", 1, None),
    53: ("B", 0, None),
    54: ("F", 0, None),
    55: ("F", 1, None),
    56: ("F", 2, None),
    57: ("F", 3, None),
    58: ("F", 4, None),
    59: ("F", 5, None),
    60: ("F", 6, None),
    61: ("F", 7, None),
    62: ("K", 0, None),
    63: ("K", 1, None),
    64: ("K", 2, None),
    65: ("K", 3, None),
    66: ("K", 4, None),
    67: ("K", 5, None),
    68: ("K", 6, None),
    69: ("K", 7, None),}

#: data-space addresses of the PORTx output registers (ATmega2560 datasheet, register summary)
PORT_ADDR = {"A": 0x22, "B": 0x25, "C": 0x28, "D": 0x2B, "E": 0x2E, "F": 0x31, "G": 0x34,
             "H": 0x102, "J": 0x105, "K": 0x108, "L": 0x10B}
#: OCRnx low byte and TCCRnA addresses; analogWrite sets COMnx1 in TCCRnA to connect the pin
OCR_ADDR = {"0A": 0x47, "0B": 0x48, "1A": 0x88, "1B": 0x8A, "1C": 0x8C, "2A": 0xB3, "2B": 0xB4,
            "3A": 0x98, "3B": 0x9A, "3C": 0x9C, "4A": 0xA8, "4B": 0xAA, "4C": 0xAC,
            "5A": 0x128, "5B": 0x12A, "5C": 0x12C}
TCCRA_ADDR = {"0": 0x44, "1": 0x80, "2": 0xB0, "3": 0x90, "4": 0xA0, "5": 0x120}
COM1_BIT = {"A": 7, "B": 5, "C": 3}

RESERVED = {0: "USART0 RX (USB serial)", 1: "USART0 TX (USB serial)", 54: "A0 (left Sharp)", 55: "A1 (right Sharp)"}


@dataclass(frozen=True)
class MotorPins:
    """TB6612FNG-style driver: PWM and two direction inputs per motor, optional standby.

    For an L298N use ENA/ENB as the PWM pins and IN1..IN4 as the direction pins, ``stby=-1``.
    """

    pwm_left: int = 5  # OC3A
    pwm_right: int = 6  # OC4A
    in1_left: int = 22
    in2_left: int = 23
    in1_right: int = 24
    in2_right: int = 25
    stby: int = 26  #: -1: no standby pin (L298N)

    def all(self) -> dict[str, int]:
        d = {k: getattr(self, k) for k in ("pwm_left", "pwm_right", "in1_left", "in2_left", "in1_right", "in2_right", "stby")}
        if self.stby < 0:
            del d["stby"]
        return d


def check_pins(pins: MotorPins) -> MotorPins:
    if pins.stby < -1:
        raise BvqError(f"--stby {pins.stby}: a pin number, or -1 for none")
    used: dict[int, str] = {}
    for role, pin in pins.all().items():
        if pin not in PINS:
            raise BvqError(f"--{role.replace('_', '-')} {pin}: the Mega has digital pins 0..69")
        if pin in RESERVED:
            raise BvqError(f"--{role.replace('_', '-')} {pin}: pin is taken by {RESERVED[pin]}")
        if role.startswith("pwm") and PINS[pin][2] is None:
            pwm = sorted(p for p, v in PINS.items() if v[2])
            raise BvqError(f"--{role.replace('_', '-')} {pin}: not a PWM pin (PWM pins: {', '.join(map(str, pwm))})")
        if pin in used:
            raise BvqError(f"pin {pin} given twice ({used[pin]} and {role})")
        used[pin] = role
    return pins


#: 16-bit timers that can count CPU cycles, in order of preference (5 drives only pins 44-46)
CYCLE_TIMERS = ("5", "4", "3", "1")


def cycle_timer(pins: MotorPins) -> str:
    """A 16-bit timer neither motor PWM pin uses: the sketch runs it at clk/1 to count decide cycles.

    Two PWM pins take at most two of the Mega's four 16-bit timers, so one is always free.
    """
    busy = {PINS[p][2][0] for p in (pins.pwm_left, pins.pwm_right)}
    return next(t for t in CYCLE_TIMERS if t not in busy)


def timer_pins(timer: str) -> list[int]:
    """The PWM pins a timer drives (they lose analogWrite when it counts cycles)."""
    return sorted(p for p, (_, _, ch) in PINS.items() if ch and ch[0] == timer)


def pwm_registers(pin: int) -> dict[str, int]:
    """Addresses the simavr harness reads to see what analogWrite did on ``pin``."""
    port, bit, timer = PINS[pin]
    assert timer is not None
    return {
        "ocr": OCR_ADDR[timer],
        "tccra": TCCRA_ADDR[timer[0]],
        "com_bit": COM1_BIT[timer[1]],
        "port": PORT_ADDR[port],
        "bit": bit,
    }


def port_bit(pin: int) -> tuple[int, int]:
    port, bit, _ = PINS[pin]
    return PORT_ADDR[port], bit
