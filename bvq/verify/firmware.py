"""The whole firmware: build any board's export (for verify, the footprint and HIL), run an
AVR sketch in simavr.

The simavr run feeds Sharp voltages on ADC0/ADC1, lets the sketch run its 50 Hz loop, and after
every tick reads the sketch's ``bvq_now`` record and the timer/port registers. A tick passes
when the reference decides the same for the ADC codes the sketch read and the bearing the
dead-reckoning twin predicts, and the OCRnx compare registers, COM bits and direction pins
drive exactly those duties (or nothing at all during a sensor fault). GPIOR0 markers give the
cycles of ``bvq_decide()`` and of the whole tick; ``bvq_decide_cycles`` is the sketch's own count
of the same call (a spare 16-bit timer at clk/1), which telemetry reports from a real robot.
"""

from __future__ import annotations

import struct
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Sequence

from elftools.elf.elffile import ELFFile

from bvq.boards import DEFAULT_BOARD, Board, get_board
from bvq.boards.avr import ArduinoAvrBoard, MotorPins
from bvq.codegen.core import FAULT_TICKS, RAIL_SHIFT, CoreOptions, dr_gain
from bvq.codegen.export import ExportOptions, export
from bvq.errors import BvqError
from bvq.pipeline import deadreckon
from bvq.pipeline import policy as pf
from bvq.pipeline import reference as ref
from bvq.pipeline import sharp
from bvq.pipeline.quantize import quantize
from bvq.verify import tools

ARDUINO_HW = "/usr/share/arduino/hardware"
#: Debian's arduino-builder keeps the ctags recipe in its own platform.txt
BUILDER_SHARE = "/usr/share/arduino-builder"
#: bvq_tick_t on AVR: packed, 23 bytes
TICK_FMT = "<IHHHBBHHHBhh"


def build(board: Board, export_dir: Path, name: str, work: Path) -> Path:
    """Build ``export_dir`` (a ``bvq export`` of ``board``) into an ELF, by the board's recipe."""
    if board.build is None:
        raise BvqError(f"{board.name} has no build of its own")
    kind = board.build.kind
    if kind == "arduino":
        return build_sketch(export_dir / name, work, board.build.fqbn)
    if kind == "make":
        tools.run(["make", "-C", export_dir], what=f"{board.name} make", timeout=300)
        return export_dir / board.elf_name(name)
    raise BvqError(f"{board.name}: no builder for build kind {kind!r}")


def build_sketch(sketch_dir: Path, build_dir: Path, fqbn: str) -> Path:
    """Compile an exported sketch folder with arduino-builder against Debian's AVR core."""
    ino = sketch_dir / f"{sketch_dir.name}.ino"
    if not ino.is_file():
        raise BvqError(f"{sketch_dir}: no {ino.name} (not a sketch folder from bvq export)")
    build_dir.mkdir(parents=True, exist_ok=True)
    tools.run(["arduino-builder", "-compile", "-hardware", ARDUINO_HW, "-hardware", BUILDER_SHARE,
               "-tools", BUILDER_SHARE, "-fqbn", fqbn, "-build-path", build_dir,
               "-prefs", "compiler.cpp.extra_flags=-DDECIMAL_DIG=__DECIMAL_DIG__", ino],
              what="arduino-builder", timeout=300)
    elf = build_dir / f"{ino.name}.elf"
    if not elf.is_file():
        raise BvqError(f"arduino-builder produced no {elf.name}")
    return elf


def build_emulator_image(board: Board, export_dir: Path) -> Path:
    """``make -C export_dir emu``: the QEMU image of a Makefile project (``-DBVQ_EMULATOR``)."""
    if not (export_dir / "Makefile").is_file():
        raise BvqError(f"{export_dir}: no Makefile (not a {board.name} project from bvq export)")
    tools.run(["make", "-C", export_dir, "emu"], what=f"{board.name} make emu", timeout=300)
    elfs = sorted(export_dir.glob("*-qemu.elf"))
    if len(elfs) != 1:
        raise BvqError(f"{export_dir}: make emu left {len(elfs)} *-qemu.elf files")
    return elfs[0]


def symbol(elf: Path, name: str) -> tuple[int, int]:
    """(address, size) of a symbol; LTO may add a ``.lto_priv.N`` suffix."""
    with open(elf, "rb") as fh:
        st = ELFFile(fh).get_section_by_name(".symtab")
        for s in st.iter_symbols():
            if s.name == name or s.name.startswith(name + "."):
                return s["st_value"], s["st_size"]
    raise BvqError(f"{elf.name}: no symbol {name}")


@dataclass
class TickResult:
    mv: tuple[int, int]
    adc: tuple[int, int]
    bearing: int
    fault: int
    decision: tuple
    duty_applied: tuple[int, int]
    pins_ok: bool
    decision_ok: bool
    bearing_ok: bool
    tick_cycles: int
    decide_cycles: int  #: simavr's exact count, mark 2 to mark 3
    board_cycles: int  #: the sketch's timer count around the same marks


def sharp_mv(cm: float) -> int:
    return int(round(sharp.voltage(cm) * 1000))


#: default scenario: (left cm or mV, right, ticks); "mV" entries are raw voltages for faults
SCENARIO: tuple[tuple[int, int, int], ...] = tuple(
    [(sharp_mv(l), sharp_mv(r), 3) for l, r in ((80, 80), (45, 30), (25, 60), (12, 14), (35, 8), (18, 18), (50, 9))]
    + [(0, sharp_mv(30), FAULT_TICKS + 1), (sharp_mv(30), sharp_mv(30), 2), (5000, sharp_mv(40), FAULT_TICKS + 1),
       (sharp_mv(20), sharp_mv(70), 3)]
)


def sketch_boards() -> tuple[ArduinoAvrBoard, ...]:
    """The boards whose sketch :func:`run_sketch` can run: Arduino AVR boards with a simavr core."""
    from bvq.boards import all_boards

    return tuple(b for b in all_boards() if isinstance(b, ArduinoAvrBoard) and b.emulator and b.emulator.kind == "simavr")


def run_sketch(policy: pf.Policy, work: Path, pins: MotorPins | None = None,
               scenario: Sequence[tuple[int, int, int]] = SCENARIO, core: CoreOptions = CoreOptions(),
               board: str = DEFAULT_BOARD) -> tuple[list[TickResult], Path]:
    """Export, build and run an AVR sketch in simavr; check every tick against the reference."""
    b = get_board(board)
    if b not in sketch_boards():
        raise BvqError(f"{board}: not an Arduino AVR board that simavr runs")
    pins = pins or b.default_pins
    out = work / f"{board}-export"
    opts = ExportOptions(name="bvq_sim", board=replace(b.default_options(), pins=asdict(pins)), core=core)
    export(policy, board, out, opts, force=True)
    elf = build(b, out, opts.name, work / f"{board}-build")
    runner = tools.build_simavr_runner(work / "simavr_runner")
    base = b.mcu.ram_base
    now_addr, now_size = symbol(elf, "bvq_now")
    if now_size != struct.calcsize(TICK_FMT):
        raise BvqError(f"bvq_now is {now_size} bytes, expected {struct.calcsize(TICK_FMT)}")
    regs_l, regs_r = b.pwm_registers(pins.pwm_left), b.pwm_registers(pins.pwm_right)
    addrs = [regs_l["tccra"], regs_l["ocr"], regs_l["port"], regs_r["tccra"], regs_r["ocr"], regs_r["port"]]
    dir_pins = list(pins.direction)
    addrs += [b.port_bit(x)[0] for x in dir_pins]
    cyc_addr, cyc_size = symbol(elf, "bvq_decide_cycles")
    if cyc_size != 2:
        raise BvqError(f"bvq_decide_cycles is {cyc_size} bytes, expected 2")
    addrs += [cyc_addr - base, cyc_addr - base + 1]
    steps = b"".join(struct.pack("<HHH", l, r, n) for l, r, n in scenario)
    (work / "steps.bin").write_bytes(steps)
    tools.run([runner, "sketch", b.emulator.mcu, elf, work / "steps.bin", work / "ticks.bin", hex(now_addr - base),
               str(now_size), *map(hex, addrs)], what="simavr sketch run", timeout=600)
    raw = (work / "ticks.bin").read_bytes()
    rec = now_size + len(addrs) + 12
    p = policy.pipeline(b.target)
    q8 = quantize(policy.q).q8
    gain = dr_gain(p, core)
    heading, guard = 0, 0
    rail = p.target.adc_max >> RAIL_SHIFT
    results = []
    for i in range(0, len(raw) - rec + 1, rec):
        now = struct.unpack(TICK_FMT, raw[i : i + now_size])
        regs = raw[i + now_size : i + now_size + len(addrs)]
        tick_cyc, dec_cyc, mv_l, mv_r = struct.unpack("<IIHH", raw[i + now_size + len(addrs) : i + rec])
        _, adc_l, adc_r, bearing, flags, fault, *dec = now
        want_bearing = deadreckon.bearing_to_goal(core.goal_heading, heading)
        at_rail = any(a <= rail or a >= p.target.adc_max - rail for a in (adc_l, adc_r))
        guard = min(guard + 1, FAULT_TICKS) if at_rail else 0
        want_fault = int(guard >= FAULT_TICKS)
        want = ref.decide(p, q8, adc_l, adc_r, bearing, flags)
        applied = (0, 0) if fault else (want.duty_left, want.duty_right)

        def eff(tccra, ocr, port, r):
            if tccra & (1 << r["com_bit"]):
                return ocr
            return 255 if port & (1 << r["bit"]) else 0

        pwm = (eff(regs[0], regs[1], regs[2], regs_l), eff(regs[3], regs[4], regs[5], regs_r))
        bits = [bool(regs[6 + k] & (1 << b.port_bit(x)[1])) for k, x in enumerate(dir_pins)]
        if fault:
            pins_ok = pwm == (0, 0) and not any(bits)
        else:
            pins_ok = pwm == (abs(applied[0]), abs(applied[1])) and bits[0] == (applied[0] >= 0) and bits[1] == (applied[0] < 0) \
                and bits[2] == (applied[1] >= 0) and bits[3] == (applied[1] < 0) and (len(bits) < 5 or bits[4])
        results.append(TickResult((mv_l, mv_r), (adc_l, adc_r), bearing, fault, tuple(dec), applied, pins_ok,
                                  tuple(dec) == tuple(want) and fault == want_fault, bearing == want_bearing,
                                  tick_cyc, dec_cyc, regs[-2] | regs[-1] << 8))
        if not fault:
            heading = deadreckon.heading_step(gain, heading, want.duty_left, want.duty_right)
    if not results:
        raise BvqError("the sketch ran no tick in simavr")
    return results, elf
