"""The one description of every telemetry and HIL message: what the Python codec and the C
header are both generated from, so they cannot drift.

A message on the wire, before framing, is::

    version u8 | type u8 | fields... (little-endian, in the order below) | crc16 u16 (big-endian)

``version`` is :data:`PROTOCOL_VERSION`; a receiver drops frames of another version (counted).
Each message type has a fixed length, which the decoder checks before the CRC.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

PROTOCOL_VERSION = 1

#: C type and :mod:`struct` code of each wire type (all little-endian on the wire).
WIRE_TYPES: dict[str, tuple[str, str]] = {
    "u8": ("uint8_t", "B"),
    "u16": ("uint16_t", "H"),
    "u32": ("uint32_t", "I"),
    "i16": ("int16_t", "h"),
}

HEADER_SIZE = 2  #: version, type
CRC_SIZE = 2

# Bits of the telemetry ``flags`` byte. Bit 0 is the decision pipeline's contact bit
# (bvq.pipeline.reference.FLAG_CONTACT), so the flags byte can be fed to the encoder as is.
FLAG_CONTACT = 0x01  #: bumper pressed or wheel stalled
FLAG_SENSOR_FAULT = 0x02  #: an ADC reading is out of the sensor's plausible range (0 or full scale)
FLAG_HIL = 0x04  #: the decision came from host-supplied inputs (HIL mode), not the robot's ADC
FLAG_MOTORS_STOPPED = 0x08  #: motors forced off (HIL host went quiet, or not started)
FLAG_TX_OVERFLOW = 0x10  #: at least one earlier telemetry frame was skipped (serial TX buffer full)

FLAG_NAMES: dict[int, str] = {
    FLAG_CONTACT: "contact",
    FLAG_SENSOR_FAULT: "sensor_fault",
    FLAG_HIL: "hil",
    FLAG_MOTORS_STOPPED: "motors_stopped",
    FLAG_TX_OVERFLOW: "tx_overflow",
}


@dataclass(frozen=True)
class Field:
    name: str
    wire: str  #: a key of WIRE_TYPES
    doc: str

    @property
    def ctype(self) -> str:
        return WIRE_TYPES[self.wire][0]

    @property
    def size(self) -> int:
        return struct.calcsize("<" + WIRE_TYPES[self.wire][1])

    @property
    def signed(self) -> bool:
        return self.wire.startswith("i")

    @property
    def lo(self) -> int:
        return -(1 << (8 * self.size - 1)) if self.signed else 0

    @property
    def hi(self) -> int:
        return (1 << (8 * self.size - 1)) - 1 if self.signed else (1 << (8 * self.size)) - 1


@dataclass(frozen=True)
class Message:
    name: str  #: C-identifier-safe, lower case
    type_id: int  #: the type byte
    direction: str  #: "robot->host" or "host->robot"
    doc: str
    fields: tuple[Field, ...]

    @property
    def body_size(self) -> int:
        return sum(f.size for f in self.fields)

    @property
    def raw_size(self) -> int:
        """Unstuffed frame: header + fields + CRC."""
        return HEADER_SIZE + self.body_size + CRC_SIZE

    @property
    def frame_size(self) -> int:
        """Bytes on the wire: leading 0x00, COBS (raw + 1 overhead byte; raw < 254), trailing 0x00."""
        return self.raw_size + 3

    @property
    def struct_format(self) -> str:
        return "<" + "".join(WIRE_TYPES[f.wire][1] for f in self.fields)

    def field(self, name: str) -> Field:
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(name)


TELEMETRY = Message(
    "telemetry", 0x01, "robot->host",
    "One control tick: what the robot read, decided and drove. Sent every N-th tick.",
    (
        Field("seq", "u16", "frame sequence number, +1 per telemetry frame sent, wraps at 65536"),
        Field("time_ms", "u32", "robot clock (millis()) at the start of the tick"),
        Field("adc_l", "u16", "left Sharp sensor, raw ADC counts (10-bit Mega, 12-bit STM32)"),
        Field("adc_r", "u16", "right Sharp sensor, raw ADC counts"),
        Field("bearing", "u16", "bearing to goal, binary angle (65536 = 360 deg)"),
        Field("mm_l", "u16", "left distance after the LUT, mm"),
        Field("mm_r", "u16", "right distance after the LUT, mm"),
        Field("state", "u16", "encoded state index"),
        Field("action", "u8", "chosen action index (argmax of the int8 Q row)"),
        Field("pwm_l", "i16", "left motor duty, signed counts (Mega 0..255, STM32 0..1000)"),
        Field("pwm_r", "i16", "right motor duty, signed counts"),
        Field("decide_cycles", "u32", "CPU cycles bvq_decide() took this tick (0 if not measured)"),
        Field("flags", "u8", "bit 0 contact, 1 sensor fault, 2 HIL, 3 motors stopped, 4 TX overflow"),
    ),
)

HIL_ENTER = Message(
    "hil_enter", 0x10, "host->robot",
    "Enter HIL mode: the robot stops reading its ADC and decides on HIL_INPUT frames only.",
    (Field("timeout_ms", "u16", "stop the motors if no HIL_INPUT arrives for this long (0 = firmware default, 90)"),),
)

HIL_EXIT = Message(
    "hil_exit", 0x11, "host->robot",
    "Leave HIL mode: back to the robot's own sensors.",
    (),
)

HIL_INPUT = Message(
    "hil_input", 0x12, "host->robot",
    "Sensor inputs for one tick in HIL mode; the robot answers with one HIL_DECISION.",
    (
        Field("seq", "u16", "host tick number, echoed in the answer"),
        Field("adc_l", "u16", "left ADC counts the simulator's sensor produced"),
        Field("adc_r", "u16", "right ADC counts"),
        Field("bearing", "u16", "bearing to goal, binary angle"),
        Field("flags", "u8", "pipeline flags (bit 0 contact)"),
    ),
)

HIL_DECISION = Message(
    "hil_decision", 0x21, "robot->host",
    "The robot's decision for one HIL_INPUT.",
    (
        Field("seq", "u16", "seq of the HIL_INPUT answered"),
        Field("mm_l", "u16", "left distance after the LUT, mm"),
        Field("mm_r", "u16", "right distance after the LUT, mm"),
        Field("state", "u16", "encoded state index"),
        Field("action", "u8", "chosen action index"),
        Field("pwm_l", "i16", "left motor duty, signed counts"),
        Field("pwm_r", "i16", "right motor duty, signed counts"),
        Field("decide_cycles", "u32", "CPU cycles bvq_decide() took"),
    ),
)

MESSAGES: tuple[Message, ...] = (TELEMETRY, HIL_ENTER, HIL_EXIT, HIL_INPUT, HIL_DECISION)
BY_TYPE: dict[int, Message] = {m.type_id: m for m in MESSAGES}
BY_NAME: dict[str, Message] = {m.name: m for m in MESSAGES}

MAX_RAW_SIZE = max(m.raw_size for m in MESSAGES)
MAX_FRAME_SIZE = max(m.frame_size for m in MESSAGES)

assert len(BY_TYPE) == len(MESSAGES) and len(BY_NAME) == len(MESSAGES)
assert MAX_RAW_SIZE < 254, "frames must stay within one COBS block"
