"""Arduino Mega 2560 (ATmega2560, 16 MHz, 8 KB RAM): the paper's board.

Pins from the Arduino AVR core's ``variants/mega/pins_arduino.h``: pin -> (port, bit, timer
channel or None). Wiring and defaults: docs/firmware.md.
"""

from __future__ import annotations

from bvq.boards.avr import (ARDUINO_AVR_CORE, ARDUINO_UPLOADERS, PIO_ATMELAVR, ArduinoAvrBoard, EncoderPins, MotorPins,
                            avr_core_flags)
from bvq.boards.base import Build, CoreCompiler, Emulator, Mcu, NvStore, Upload
from bvq.pipeline.targets import Target

PINS = {
    0: ("E", 0, None), 1: ("E", 1, None), 2: ("E", 4, "3B"), 3: ("E", 5, "3C"),
    4: ("G", 5, "0B"), 5: ("E", 3, "3A"), 6: ("H", 3, "4A"), 7: ("H", 4, "4B"),
    8: ("H", 5, "4C"), 9: ("H", 6, "2B"), 10: ("B", 4, "2A"), 11: ("B", 5, "1A"),
    12: ("B", 6, "1B"), 13: ("B", 7, "0A"), 14: ("J", 1, None), 15: ("J", 0, None),
    16: ("H", 1, None), 17: ("H", 0, None), 18: ("D", 3, None), 19: ("D", 2, None),
    20: ("D", 1, None), 21: ("D", 0, None), 22: ("A", 0, None), 23: ("A", 1, None),
    24: ("A", 2, None), 25: ("A", 3, None), 26: ("A", 4, None), 27: ("A", 5, None),
    28: ("A", 6, None), 29: ("A", 7, None), 30: ("C", 7, None), 31: ("C", 6, None),
    32: ("C", 5, None), 33: ("C", 4, None), 34: ("C", 3, None), 35: ("C", 2, None),
    36: ("C", 1, None), 37: ("C", 0, None), 38: ("D", 7, None), 39: ("G", 2, None),
    40: ("G", 1, None), 41: ("G", 0, None), 42: ("L", 7, None), 43: ("L", 6, None),
    44: ("L", 5, "5C"), 45: ("L", 4, "5B"), 46: ("L", 3, "5A"), 47: ("L", 2, None),
    48: ("L", 1, None), 49: ("L", 0, None), 50: ("B", 3, None), 51: ("B", 2, None),
    52: ("B", 1, None), 53: ("B", 0, None), 54: ("F", 0, None), 55: ("F", 1, None),
    56: ("F", 2, None), 57: ("F", 3, None), 58: ("F", 4, None), 59: ("F", 5, None),
    60: ("F", 6, None), 61: ("F", 7, None), 62: ("K", 0, None), 63: ("K", 1, None),
    64: ("K", 2, None), 65: ("K", 3, None), 66: ("K", 4, None), 67: ("K", 5, None),
    68: ("K", 6, None), 69: ("K", 7, None),
}

BOARD = ArduinoAvrBoard(
    name="arduino-mega",
    title="Arduino Mega 2560",
    # 10-bit ADC on AVCC = 5 V; analogWrite 0..255; 16 MHz.
    target=Target("arduino-mega", adc_bits=10, vref_mv=5000, pwm_max=255, f_cpu_hz=16_000_000),
    mcu=Mcu("atmega2560", flash_bytes=253_952, ram_bytes=8192, ram_base=0x800000, int_bytes=1),
    build=Build("arduino", fqbn="arduino:avr:mega:cpu=atmega2560", tools=("arduino-builder", "avr-gcc")),
    emulator=Emulator("simavr", mcu="atmega2560", package="simavr libsimavr-dev"),
    core_cc=CoreCompiler("avr-gcc", avr_core_flags("atmega2560", 16_000_000), harness="avr"),
    tables_in_flash=True,
    doc="the paper's board; TB6612FNG or L298N on any PWM pins",
    pins=PINS,
    reserved={0: "USART0 RX (USB serial)", 1: "USART0 TX (USB serial)", 54: "A0 (left Sharp)", 55: "A1 (right Sharp)"},
    cycle_timers=("5", "4", "3", "1"),  # 5 drives only pins 44-46
    default_pins=MotorPins(pwm_left=5, pwm_right=6, in1_left=22, in2_left=23, in1_right=24, in2_right=25, stby=26),
    interrupts={2: 4, 3: 5, 18: 3, 19: 2, 20: 1, 21: 0},
    default_encoders=EncoderPins(enc_left_a=2, enc_left_b=28, enc_right_a=3, enc_right_b=29),
    adc_vector=29,  # ADC_vect_num in avr-libc's io header
    encoder_kinds=("quadrature", "single", "none"),
    nv=NvStore("EEPROM", "arduino/bvq_nv.c.j2", size=4096),  # 100,000 write cycles a byte
    # the stk500v2 bootloader (avrdude's "wiring"), boards.txt's mega.menu.cpu.atmega2560.upload.*
    upload=Upload(ARDUINO_UPLOADERS, avrdude_part="atmega2560", programmer="wiring", baud=115200,
                  core=ARDUINO_AVR_CORE, pio_platform=PIO_ATMELAVR, pio_board="megaatmega2560"),
)

BOARDS = (BOARD,)
