"""An exported AVR sketch, built and run in simavr (``harness/simavr_sketch.c``), checked tick by
tick against the board's twin, :mod:`bvq.pipeline.tick`.

The run puts Sharp voltages on ADC0/ADC1 and real edges on the encoder pins (channel A on its
external-interrupt pin, channel B set first for the direction) between ticks, lets the sketch
run its own 50 Hz loop, and after every tick reads the sketch's ``bvq_now`` and the timer and
port registers. A tick passes when (1) the counters the sketch read are the edges it was sent
(the interrupt counted every one, in the right direction), (2) the twin, fed the ADC codes,
counters and flags the sketch read, gives the same pose, bearing, arrival, fault, decision and
driven duties (on a board that learns its Sharp floor the twin is fed simavr's conversion of the
voltages, and the sketch's corrected codes must be the twin's), and (3) the OCRnx compare registers, COM bits and direction pins drive exactly
those duties (nothing at all on a fault or after arrival). GPIOR0 marks give the cycles of
``bvq_decide()`` and of the whole tick; the harness also times every interrupt from its vector
to the end of its ``reti`` (the encoders', the ADC's, and the cycles any interrupt spent inside
the tick and inside the timed decision), and can put a step's voltages on the ADC a set time
before the tick that should read them (``lead_cycles``: how old the samples a tick reads are).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NamedTuple, Sequence

from bvq.boards import DEFAULT_BOARD, all_boards, get_board
from bvq.boards.avr import ArduinoAvrBoard, MotorPins
from bvq.codegen.core import keeps_goal_w
from bvq.codegen.export import ExportOptions, export
from bvq.codegen.online import OnlineOptions, online_twin
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline import sharp
from bvq.pipeline import tick as tk
from bvq.pipeline.quantize import quantize
from bvq.pipeline.spec import Pipeline
from bvq.robot import DEFAULT as DEFAULT_ROBOT
from bvq.robot import RobotProfile
from bvq.robot.profile import odo_params
from bvq.verify import firmware, tools
from bvq.verify.runners import runner_for

#: bvq_tick_t on AVR: packed, 40 bytes; 41 where the decision keeps the goal's w after its
#: action (``tick_fmt``)
TICK_FMT = "<IHHHHHhhHBBBBBHHHB{}hhhh"
ENC_MODES = {"none": 0, "single": 1, "quadrature": 2}
#: the harness's figures after the snapshot and registers (harness/simavr_sketch.c)
RECORD_FMT = "<IIHHIHIIIHIHII"


def sharp_mv(cm: float) -> int:
    return int(round(sharp.voltage(cm) * 1000))


class Step(NamedTuple):
    mv_l: int  #: Sharp output on ADC0 (or a raw fault voltage)
    mv_r: int
    ticks: int
    edges_l: int  #: encoder edges sent after each of these ticks (sign: direction)
    edges_r: int


#: the default run: situations at the sensors while the wheels turn, both rails (the guard
#: stops the motors), then a drive to a goal 300 mm ahead until the robot arrives and stops
SCENARIO: tuple[Step, ...] = tuple(
    [Step(sharp_mv(l), sharp_mv(r), 3, el, er) for (l, r), (el, er) in zip(
        ((80, 80), (45, 30), (25, 60), (12, 14), (35, 8), (18, 18), (50, 9)),
        ((20, 20), (12, 25), (25, 9), (-15, -15), (30, -30), (0, 4), (40, 40)))]
    + [Step(0, sharp_mv(30), tk.FAULT_TICKS + 1, 5, 5), Step(sharp_mv(30), sharp_mv(30), 2, 10, 10),
       Step(5000, sharp_mv(40), tk.FAULT_TICKS + 1, 0, 0), Step(sharp_mv(70), sharp_mv(70), 30, 40, 41)]
)
#: the goal of the run: near enough to arrive within the scenario
GOAL_MM = (300, 40)


@dataclass
class TickResult:
    mv: tuple[int, int]
    adc: tuple[int, int]
    enc: tuple[int, int]
    bearing: int
    fault: int
    arrived: int
    decision: tuple
    driven: tuple[int, int]
    enc_ok: bool  #: the sketch counted every edge it was sent
    twin_ok: bool  #: pose, bearing, arrival, fault, decision and duties are the twin's
    pins_ok: bool  #: the registers drive those duties
    tick_cycles: int
    decide_cycles: int  #: simavr's exact count, mark 2 to mark 3
    board_cycles: int  #: the sketch's timer count around the same marks
    isr_cycles: int  #: the longest encoder interrupt of the tick, vector to reti (0: none)
    isr_count: int
    learn_cycles: int = 0  #: an online-learning sketch's bvq_sense_learn (marks 5 to 6; 0: none)
    tick_isr_cycles: int = 0  #: cycles in interrupts (any) that ran inside the tick (marks 1 to 4)
    decide_isr_cycles: int = 0  #: the same inside the timed decision (marks 2 to 3)
    decide_isr_count: int = 0  #: interrupts entered inside the timed decision
    adc_isr_max: int = 0  #: the longest ADC interrupt since the last tick, vector to reti
    adc_isr_count: int = 0  #: ADC interrupts since the last tick
    adc_isr_total: int = 0  #: their cycles together
    period_cycles: int = 0  #: cycles since the last tick's end (the period they ran in)

    @property
    def ok(self) -> bool:
        return self.enc_ok and self.twin_ok and self.pins_ok


def sketch_boards() -> tuple[ArduinoAvrBoard, ...]:
    """The boards :func:`run_sketch` can run: Arduino AVR boards with a simavr core."""
    return tuple(b for b in all_boards()
                 if isinstance(b, ArduinoAvrBoard) and b.emulator and runner_for(b).runs_sketch)


def run_sketch(policy: pf.Policy, work: Path, pins: MotorPins | None = None, scenario: Sequence[Step] = SCENARIO,
               robot: RobotProfile = DEFAULT_ROBOT, board: str = DEFAULT_BOARD,
               online: OnlineOptions | None = None, lead_cycles: int = 0) -> tuple[list[TickResult], Path]:
    """Export, build and run an AVR sketch in simavr; check every tick (see the module docstring);
    ``online``: the online-learning sketch, against the twin with its learner; ``lead_cycles`` > 0:
    each step's voltages reach the ADC that many cycles before the tick that should read them
    (0: right after the step before it ends)."""
    b = get_board(board)
    if b not in sketch_boards():
        raise BvqError(f"{board}: not an Arduino AVR board that simavr runs")
    robot = replace(robot, board=replace(robot.board, name=board),
                    goal=replace(robot.goal, x_mm=float(GOAL_MM[0]), y_mm=float(GOAL_MM[1])))
    pins = pins or b.default_pins
    opts = ExportOptions(name="bvq_sim", robot=robot, pins={**vars(pins)}, online=online)
    out = work / f"{board}-export"
    export(policy, board, out, opts, force=True)
    elf = firmware.build(b, out, opts.name, work / f"{board}-build")
    fmt = tick_fmt(policy.pipeline(b.target), online)
    raw, regs = _simulate(b, opts, elf, work, scenario, pins, lead_cycles, fmt)
    return _check(policy, b, robot, pins, scenario, raw, fmt, regs, online), elf


def tick_fmt(p: Pipeline, online: OnlineOptions | None) -> str:
    """``bvq_now``'s layout for this export: the goal's w in the decision where bvq_decide keeps it
    for bvq_settle (``keeps_goal_w``)."""
    return TICK_FMT.format("B" if keeps_goal_w(p, online is not None) else "")


def _simulate(b: ArduinoAvrBoard, opts: ExportOptions, elf: Path, work: Path, scenario, pins, lead: int, fmt: str):
    exe = tools.build_simavr_sketch(work / "simavr_sketch")
    base = b.mcu.ram_base
    now_addr, now_size = firmware.symbol(elf, "bvq_now")
    if now_size != struct.calcsize(fmt):
        raise BvqError(f"bvq_now is {now_size} bytes, expected {struct.calcsize(fmt)}")
    regs_l, regs_r = b.pwm_registers(pins.pwm_left), b.pwm_registers(pins.pwm_right)
    addrs = [regs_l["tccra"], regs_l["ocr"], regs_l["port"], regs_r["tccra"], regs_r["ocr"], regs_r["port"]]
    addrs += [b.port_bit(x)[0] for x in pins.direction]
    cyc_addr, cyc_size = firmware.symbol(elf, "bvq_decide_cycles")
    if cyc_size != 2:
        raise BvqError(f"bvq_decide_cycles is {cyc_size} bytes, expected 2")
    addrs += [cyc_addr - base, cyc_addr - base + 1]
    kind = opts.robot.encoders.kind
    enc = b.encoder_pins(opts.board_options(b))
    wheels = []
    for a, bb in (("enc_left_a", "enc_left_b"), ("enc_right_a", "enc_right_b")):
        pa, pb = b.pins[getattr(enc, a)], b.pins[getattr(enc, bb)]
        wheels += [pa[0], str(pa[1]), pb[0], str(pb[1]), str(b.interrupts[getattr(enc, a)] + 1)]
    (work / "steps.bin").write_bytes(b"".join(struct.pack("<HHHhh", *s) for s in scenario))
    tools.run([exe, b.emulator.mcu, elf, work / "steps.bin", work / "ticks.bin", hex(now_addr - base), str(now_size),
               str(ENC_MODES[kind]), *wheels, str(b.adc_vector), str(lead), *map(hex, addrs)],
              what="simavr sketch run", timeout=600)
    return (work / "ticks.bin").read_bytes(), addrs


def _pins_drive(b: ArduinoAvrBoard, pins: MotorPins, regs: bytes, driven: tuple[int, int]) -> bool:
    def eff(tccra, ocr, port, r):
        if tccra & (1 << r["com_bit"]):
            return ocr
        return 255 if port & (1 << r["bit"]) else 0

    rl, rr = b.pwm_registers(pins.pwm_left), b.pwm_registers(pins.pwm_right)
    pwm = (eff(regs[0], regs[1], regs[2], rl), eff(regs[3], regs[4], regs[5], rr))
    bits = [bool(regs[6 + k] & (1 << b.port_bit(x)[1])) for k, x in enumerate(pins.direction)]
    if driven == (0, 0) and not any(bits[:4]):
        return pwm == (0, 0)  # motors off: fault or arrival
    return pwm == (abs(driven[0]), abs(driven[1])) and bits[0] == (driven[0] >= 0) and bits[1] == (driven[0] < 0) \
        and bits[2] == (driven[1] >= 0) and bits[3] == (driven[1] < 0) and (len(bits) < 5 or bits[4])


def _check(policy, b, robot, pins, scenario, raw: bytes, fmt: str, addrs, online=None) -> list[TickResult]:
    p = policy.pipeline(b.target)
    q8 = quantize(policy.q).q8
    learner = online_twin(policy, online, q8, robot, p.target) if online is not None else None
    state = tk.BoardState.start(odo_params(robot, p.target.pwm_max), GOAL_MM, learner)
    edges = [e for s in scenario for e in [(s.edges_l, s.edges_r)] * s.ticks]
    count = [0, 0]
    now_size = struct.calcsize(fmt)
    rec = now_size + len(addrs) + struct.calcsize(RECORD_FMT)
    results = []
    for k, i in enumerate(range(0, len(raw) - rec + 1, rec)):
        now = struct.unpack(fmt, raw[i : i + now_size])
        regs = raw[i + now_size : i + now_size + len(addrs)]
        tick_cyc, dec_cyc, mv_l, mv_r, isr_max, isr_n, learn_cyc, *isr = struct.unpack(
            RECORD_FMT, raw[i + now_size + len(addrs): i + rec])
        _, adc_l, adc_r, enc_l, enc_r, bearing, x, y, head, flags, fault, arrived, mem_l, mem_r, *rest = now
        dec, driven = (*rest[:4], *rest[-4:-2]), tuple(rest[-2:])  # the goal's w (if kept) left out
        read = _raw_codes(learner, (mv_l, mv_r), (adc_l, adc_r))
        o = tk.tick(p, q8, state, *read, enc_l, enc_r, flags)
        twin = (o.bearing, *o.pose, int(o.fault), int(o.arrived), o.memory, tuple(o.decision), o.driven,
                _read(learner, read))
        mine = (bearing, x, y, head, fault, arrived, (mem_l, mem_r), dec, driven, (adc_l, adc_r))
        results.append(TickResult((mv_l, mv_r), read, (enc_l, enc_r), bearing, fault, arrived, dec, driven,
                                  (enc_l, enc_r) == tuple(c & 0xFFFF for c in count), twin == mine,
                                  _pins_drive(b, pins, regs, driven), tick_cyc, dec_cyc, regs[-2] | regs[-1] << 8,
                                  isr_max, isr_n, learn_cyc, *isr))
        _count_edges(robot, count, state, edges[k] if k < len(edges) else (0, 0))
    if not results:
        raise BvqError("the sketch ran no tick in simavr")
    return results


#: simavr's ADC: code = min(1023, mV x 1023 / AVCC) (avr_adc.c), AVCC 5000 mV (simavr_load.h)
SIMAVR_AVCC_MV = 5000


def _raw_codes(learner, mv: tuple[int, int], seen: tuple[int, int]) -> tuple[int, int]:
    """The codes the ADC read: the tick record's own, or on a board that learns its Sharp floor
    (whose record holds the corrected codes) simavr's conversion of the voltages."""
    if learner is None or learner.fp is None:
        return seen
    return tuple(min(1023, v * 1023 // SIMAVR_AVCC_MV) for v in mv)


def _read(learner, raw: tuple[int, int]) -> tuple[int, int]:
    """The codes the LUT read after the tick: the Sharp floor's (Online.read), else the raw ones."""
    if learner is None or learner.fp is None:
        return raw
    return learner.floor.fix(learner.fp, 0, raw[0]), learner.floor.fix(learner.fp, 1, raw[1])


def _count_edges(robot: RobotProfile, count: list[int], state: tk.BoardState, edges) -> None:
    """What the counters must read next tick: quadrature counts the edges' own direction, a
    single channel the direction the tick's duties gave its wheel (``state.wheel``, the
    reference tick's :mod:`bvq.pipeline.wheel_dir`)."""
    for w in (0, 1):
        if robot.encoders.kind == "quadrature":
            count[w] += edges[w]
        elif robot.encoders.kind == "single":
            count[w] += abs(edges[w]) * state.wheel.dirs[w]

