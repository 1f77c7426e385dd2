"""Arduino Uno and Nano (ATmega328P, 16 MHz, 32 KB flash, 2 KB RAM): what most small robots carry.

Pins from the Arduino AVR core's ``variants/standard/pins_arduino.h`` (the Nano's extra A6/A7
are analog only, so the two boards share the digital table): pin -> (port, bit, timer channel
or None). Timer 1 is the only 16-bit timer, so it counts decide cycles and its PWM pins 9 and
10 cannot drive a motor. D2 and D3 are INT0/INT1, left free for wheel encoders.
"""

from __future__ import annotations

from dataclasses import replace

from bvq.boards.avr import (ARDUINO_AVR_CORE, ARDUINO_UPLOADERS, PIO_ATMELAVR, ArduinoAvrBoard, EncoderPins, MotorPins,
                            avr_core_flags)
from bvq.boards.base import Build, CoreCompiler, Emulator, Mcu, NvStore, Upload
from bvq.pipeline.targets import Target

PINS = {
    0: ("D", 0, None), 1: ("D", 1, None), 2: ("D", 2, None), 3: ("D", 3, "2B"),
    4: ("D", 4, None), 5: ("D", 5, "0B"), 6: ("D", 6, "0A"), 7: ("D", 7, None),
    8: ("B", 0, None), 9: ("B", 1, "1A"), 10: ("B", 2, "1B"), 11: ("B", 3, "2A"),
    12: ("B", 4, None), 13: ("B", 5, None), 14: ("C", 0, None), 15: ("C", 1, None),
    16: ("C", 2, None), 17: ("C", 3, None), 18: ("C", 4, None), 19: ("C", 5, None),
}

UNO = ArduinoAvrBoard(
    name="arduino-uno",
    title="Arduino Uno",
    # the same 10-bit ADC on AVCC = 5 V, analogWrite 0..255 and 16 MHz as the Mega
    target=Target("arduino-uno", adc_bits=10, vref_mv=5000, pwm_max=255, f_cpu_hz=16_000_000),
    mcu=Mcu("atmega328p", flash_bytes=32_256, ram_bytes=2048, ram_base=0x800000, int_bytes=1),
    build=Build("arduino", fqbn="arduino:avr:uno", tools=("arduino-builder", "avr-gcc")),
    emulator=Emulator("simavr", mcu="atmega328p", package="simavr libsimavr-dev"),
    core_cc=CoreCompiler("avr-gcc", avr_core_flags("atmega328p", 16_000_000), harness="avr"),
    tables_in_flash=True,
    doc="ATmega328P, 2 KB RAM; motors on D5/D6 (timer 0), encoders on D2/D3",
    pins=PINS,
    reserved={0: "USART RX (USB serial)", 1: "USART TX (USB serial)", 14: "A0 (left Sharp)", 15: "A1 (right Sharp)"},
    cycle_timers=("1",),
    default_pins=MotorPins(pwm_left=5, pwm_right=6, in1_left=7, in2_left=8, in1_right=12, in2_right=13, stby=4),
    interrupts={2: 0, 3: 1},
    default_encoders=EncoderPins(enc_left_a=2, enc_left_b=16, enc_right_a=3, enc_right_b=17),
    adc_vector=21,  # ADC_vect_num in avr-libc's io header
    encoder_kinds=("quadrature", "single", "none"),
    nv=NvStore("EEPROM", "arduino/bvq_nv.c.j2", size=1024),
    # optiboot (STK500 v1, avrdude's "arduino"), boards.txt's uno.upload.*
    upload=Upload(ARDUINO_UPLOADERS, avrdude_part="atmega328p", programmer="arduino", baud=115200,
                  core=ARDUINO_AVR_CORE, pio_platform=PIO_ATMELAVR, pio_board="uno"),
)

NANO = replace(
    UNO,
    name="arduino-nano",
    title="Arduino Nano",
    target=replace(UNO.target, name="arduino-nano"),
    build=replace(UNO.build, fqbn="arduino:avr:nano:cpu=atmega328"),
    # cpu=atmega328 is the new (optiboot, 115200) bootloader: PlatformIO's nanoatmega328new
    upload=replace(UNO.upload, pio_board="nanoatmega328new"),
    doc="the Uno's ATmega328P on a breadboard module; same pins",
)

BOARDS = (UNO, NANO)
