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

PROTOCOL_VERSION = 2  #: 2: pose, encoders and arrival; GOAL/ACK; HELLO; HIL sends encoder counts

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
FLAG_ARRIVED = 0x20  #: the board's odometry says it is at the goal: the motors are off

FLAG_NAMES: dict[int, str] = {
    FLAG_CONTACT: "contact",
    FLAG_SENSOR_FAULT: "sensor_fault",
    FLAG_HIL: "hil",
    FLAG_MOTORS_STOPPED: "motors_stopped",
    FLAG_TX_OVERFLOW: "tx_overflow",
    FLAG_ARRIVED: "arrived",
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
    "One control tick: what the robot read, estimated, decided and drove. Sent every N-th tick.",
    (
        Field("seq", "u16", "frame sequence number, +1 per telemetry frame due (one skipped for a full TX "
                            "buffer uses its number too, so the host sees the gap), wraps at 65536"),
        Field("time_ms", "u32", "robot clock (millis()) at the start of the tick"),
        Field("adc_l", "u16", "left Sharp sensor, raw ADC counts (10-bit AVR, 12-bit STM32); on a board that "
                              "learns its Sharp floor, the corrected counts the LUT read"),
        Field("adc_r", "u16", "right Sharp sensor, ADC counts (as adc_l)"),
        Field("enc_l", "u16", "left wheel-encoder counter (0 without encoders)"),
        Field("enc_r", "u16", "right wheel-encoder counter"),
        Field("bearing", "u16", "bearing to the goal from the odometry, binary angle (65536 = 360 deg)"),
        Field("x_mm", "i16", "odometric position ahead of the start pose, mm"),
        Field("y_mm", "i16", "odometric position left of the start pose, mm"),
        Field("heading", "u16", "odometric heading from the start pose, binary angle"),
        Field("mm_l", "u16", "left distance after the LUT, mm"),
        Field("mm_r", "u16", "right distance after the LUT, mm"),
        Field("state", "u16", "encoded state index"),
        Field("action", "u8", "action index: the argmax of the int8 Q row, or the held one (decision period)"),
        Field("mem_l", "u8", "memory counter, left: ticks a near reading is still remembered (0 without a memory)"),
        Field("mem_r", "u8", "memory counter, right"),
        Field("pwm_l", "i16", "left motor duty driven, signed counts (0 on a fault or after arrival)"),
        Field("pwm_r", "i16", "right motor duty driven, signed counts"),
        Field("decide_cycles", "u32", "CPU cycles bvq_decide() took this tick (0 if not measured)"),
        Field("rx_errors", "u16", "frames the robot refused so far (bad CRC, length, version), wraps"),
        Field("flags", "u8", "bit 0 contact, 1 sensor fault, 2 HIL, 3 motors stopped, 4 TX overflow, 5 arrived"),
    ),
)

HELLO = Message(
    "hello", 0x02, "robot->host",
    "Who is talking: sent at boot and then once a second, so a monitor attaching later knows the policy.",
    (
        Field("policy", "u32", "the first 32 bits of the policy file's sha256"),
        Field("robot", "u32", "the first 32 bits of the robot profile's geometry sha256"),
        Field("n_states", "u16", "states of the policy's encoder"),
        Field("n_actions", "u8", "actions of its action set"),
    ),
)

HIL_ENTER = Message(
    "hil_enter", 0x10, "host->robot",
    "Enter HIL mode: the robot decides on HIL_INPUT frames only, from the start pose (odometry reset, counters from 0).",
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
        Field("enc_l", "u16", "left wheel-encoder counter the simulator's wheel produced"),
        Field("enc_r", "u16", "right wheel-encoder counter"),
        Field("flags", "u8", "pipeline flags (bit 0 contact)"),
    ),
)

GOAL = Message(
    "goal", 0x13, "host->robot",
    "A new goal, mm from the start pose; clears the arrival. The robot answers with ACK.",
    (
        Field("x_mm", "i16", "ahead of the start pose, mm"),
        Field("y_mm", "i16", "left of the start pose, mm"),
    ),
)

HIL_DECISION = Message(
    "hil_decision", 0x21, "robot->host",
    "The robot's tick for one HIL_INPUT: its estimate, its decision, what it drove.",
    (
        Field("seq", "u16", "seq of the HIL_INPUT answered"),
        Field("bearing", "u16", "bearing to the goal from the robot's odometry"),
        Field("x_mm", "i16", "odometric position, mm"),
        Field("y_mm", "i16", "odometric position, mm"),
        Field("heading", "u16", "odometric heading, binary angle"),
        Field("mm_l", "u16", "left distance after the LUT, mm"),
        Field("mm_r", "u16", "right distance after the LUT, mm"),
        Field("state", "u16", "encoded state index"),
        Field("action", "u8", "action index (the held one between decisions)"),
        Field("mem_l", "u8", "memory counter, left"),
        Field("mem_r", "u8", "memory counter, right"),
        Field("pwm_l", "i16", "left motor duty driven, signed counts"),
        Field("pwm_r", "i16", "right motor duty driven, signed counts"),
        Field("status", "u8", "bit 0 sensor fault, bit 1 arrived"),
        Field("decide_cycles", "u32", "CPU cycles bvq_decide() took"),
    ),
)

ACK = Message(
    "ack", 0x22, "robot->host",
    "The answer to a command frame (GOAL).",
    (
        Field("of_type", "u8", "the type byte of the command answered"),
        Field("status", "u8", "0: done"),
        Field("rx_errors", "u16", "frames the robot refused so far"),
    ),
)

#: LEARN's ops (the learner's commands; the C's BVQ_ONLINE_* and bvq.pipeline.tick's share 1..3)
LEARN_STATUS_OP, LEARN_PAUSE, LEARN_RESUME, LEARN_RESET, LEARN_SAVE = 0, 1, 2, 3, 4
#: LEARN_STATUS's ``boot``: where the live table came from at power-up
BOOT_NAMES = {0: "the flash table (nothing saved)", 1: "the saved table", 2: "the flash table (the saved one is "
              "another policy's or format's)", 3: "the flash table (the saved one failed its CRC)"}
TABLE_ENTRIES = 16  #: table entries a TABLE frame carries

LEARN = Message(
    "learn", 0x14, "host->robot",
    "A command to an online-learning board's learner: 0 status, 1 pause, 2 resume, 3 reset (the flash "
    "table, the saved copy void), 4 save now. The board answers with LEARN_STATUS.",
    (Field("op", "u8", "0 status, 1 pause, 2 resume, 3 reset, 4 save"),),
)

TABLE_REQ = Message(
    "table_req", 0x15, "host->robot",
    "Asks an online-learning board for 16 entries of its live table; it answers with TABLE.",
    (Field("first", "u16", "index of the first entry (state-major: state * n_actions + action)"),),
)

LEARN_STATUS = Message(
    "learn_status", 0x23, "robot->host",
    "An online-learning board's learner: at boot, with every HELLO, and in answer to LEARN.",
    (
        Field("policy", "u32", "the first 32 bits of the policy file's sha256 (as HELLO's)"),
        Field("n_q", "u16", "entries of the live table (n_states * n_actions)"),
        Field("updates", "u32", "TD updates since the table's start (wraps)"),
        Field("saves", "u16", "saves of the table completed since boot"),
        Field("boot", "u8", "the table at boot: 0 the flash table (nothing saved), 1 the saved one, 2 the flash "
                            "table (the saved one is another policy's or format's), 3 the flash table (bad CRC)"),
        Field("flags", "u8", "bit 0 paused, bit 1 a save under way, bit 2 the table is frozen (only the wheel "
                             "trim and the Sharp floor learn), bit 3 the board learns a wheel trim, bit 4 it "
                             "learns its Sharp floor"),
        Field("of_op", "u8", "the LEARN op answered (0xFF: sent unasked)"),
        Field("rx_errors", "u16", "frames the robot refused so far"),
        Field("trim", "i16", "the wheel trim t, 1/1024 of a duty (> 0 slows the left wheel; 0 without a trim)"),
        Field("trim_limit", "u16", "the trim's constants (bvq.pipeline.trim.TrimParams; all 0 without a trim): "
                                   "|t| at most"),
        Field("trim_step", "u8", "t's move per counted window"),
        Field("trim_leak", "u8", "the leaky sums' shift"),
        Field("trim_count_shift", "u8", "a window's counts >> this"),
        Field("trim_duty_shift", "u8", "a window's duty sum >> this"),
        Field("floor_l", "u8", "the left Sharp's floor f, in units of 2^floor_unit_shift codes (0 without a "
                               "floor)"),
        Field("floor_r", "u8", "the right Sharp's"),
        Field("floor_nominal", "u8", "the floor's constants (bvq.pipeline.sensor_floor.FloorParams; all 0 "
                                     "without a floor): the floor the LUT assumes, units"),
        Field("floor_start", "u8", "f at boot and its ceiling, units"),
        Field("floor_low", "u8", "f at least, units"),
        Field("floor_unit_shift", "u8", "a unit is 2^this codes"),
        Field("floor_adc_max", "u16", "the ADC's full-scale code"),
        Field("floor_rail", "u16", "codes this near a rail are not readings (the guard's)"),
    ),
)

TABLE = Message(
    "table", 0x24, "robot->host",
    "16 entries of the live table (Q8.8, value / 256 reward units) in answer to TABLE_REQ.",
    (
        Field("first", "u16", "index of the first entry"),
        Field("n_q", "u16", "entries of the whole table"),
        Field("updates", "u32", "TD updates when sent: equal across a read, or the table moved"),
        *(Field(f"q{i}", "i16", f"entry first + {i} (0 past the end)") for i in range(TABLE_ENTRIES)),
    ),
)

SENSORS_REQ = Message(
    "sensors_req", 0x16, "host->robot",
    "Calibration (`bvq calibrate`): send the raw ADC codes of the next `ticks` control ticks as SENSORS "
    "frames, in place of TELEMETRY; 0 stops.",
    (Field("ticks", "u16", "control ticks to report (0: stop)"),),
)

SENSORS = Message(
    "sensors", 0x25, "robot->host",
    "One control tick's Sharp readings as the ADC gave them, in answer to SENSORS_REQ: on a board that "
    "learns its Sharp floor, before the floor's correction.",
    (
        Field("left", "u16", "ticks of the request still to report after this one"),
        Field("time_ms", "u32", "robot clock at the start of the tick"),
        Field("adc_l", "u16", "left Sharp, the raw ADC code"),
        Field("adc_r", "u16", "right Sharp, the raw ADC code"),
    ),
)

MESSAGES: tuple[Message, ...] = (TELEMETRY, HELLO, HIL_ENTER, HIL_EXIT, HIL_INPUT, GOAL, LEARN, TABLE_REQ,
                                 SENSORS_REQ, HIL_DECISION, ACK, LEARN_STATUS, TABLE, SENSORS)
BY_TYPE: dict[int, Message] = {m.type_id: m for m in MESSAGES}
BY_NAME: dict[str, Message] = {m.name: m for m in MESSAGES}

MAX_RAW_SIZE = max(m.raw_size for m in MESSAGES)
MAX_FRAME_SIZE = max(m.frame_size for m in MESSAGES)

assert len(BY_TYPE) == len(MESSAGES) and len(BY_NAME) == len(MESSAGES)
assert MAX_RAW_SIZE < 254, "frames must stay within one COBS block"
