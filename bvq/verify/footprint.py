"""``bvq verify-footprint``: what the controller costs in flash and RAM, read from the ELF.

Controller bytes are the symbols the generated code owns: the Q-table ``bvq_q``, the LUT
``bvq_lut``, the other tables (the duties and goal gains; the odometry's sine and arctangent) and
the controller state (the tick record ``bvq_now``, the board's state ``bvq_st``: odometry, rail
guard, memory, decision hold, and on an online-learning board the learner with its int16 table;
the encoder counters, the loop deadline, the cycle counts, the table store's ``bvq_nv``). A
symbol is in flash or RAM by its address. The decision code is reported beside them, not counted in the 1 kB budget (the
paper's "<1 kB" is the table memory). Without a compiler the sizes are computed from the
pipeline and labelled "not measured".
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from elftools.elf.constants import SH_FLAGS
from elftools.elf.elffile import ELFFile

from bvq.boards import Board, get_board
from bvq.errors import BvqError
from bvq.codegen.core import ATAN_EVERY, lut_context, lut_span
from bvq.codegen.export import ExportOptions, export
from bvq.codegen.online import trim_for
from bvq.pipeline import policy as pf
from bvq.pipeline import trig
from bvq.robot import RobotProfile, on_board, trained_for
from bvq.robot.curve import unit_pipeline
from bvq.verify import firmware, sketch, tools

LIMIT = 1024
#: RAM a board must keep free beyond its static data: the stack of the tick and its interrupts
#: (each MCU's ``stack_reserve``; this is the default, the ATtiny85 keeps 256 B, its measured 193 B and a margin)
STACK_RESERVE = 512
#: the least share of every budget a build must leave spare (issue 23: the next stage needs room)
HEADROOM = 0.05
#: time budgets, us: the whole tick (the 20 ms loop's), the tick's own CPU time without the
#: interrupts that landed in it (issue 23's target with the ADC in the background), the timed
#: decision (bvq_decide; on an online board bvq_decide + bvq_settle: state, update, choice, duty, trim)
TICK_US, TICK_CPU_US, DECIDE_US, DECIDE_ONLINE_US = 300, 100, 20, 60
TABLES = {"bvq_q": "Q-table", "bvq_lut": "LUT", "bvq_lut_r": "LUT", "bvq_lut_d": "LUT", "bvq_lut_r_d": "LUT",
          "bvq_duties": "other tables", "bvq_goal_k": "other tables",
          "bvq_sin_t": "odometry tables", "bvq_atan_a": "odometry tables",
          "bvq_atan_d": "odometry tables"}
#: the core's functions, reported beside the budget (LTO may inline some into others)
CODE = ("bvq_decide", "bvq_adc_to_mm", "bvq_mm", "bvq_sense", "bvq_settle", "bvq_odo", "bvq_atan2", "bvq_sin_q14",
        "bvq_reset", "bvq_set_goal")
STATE = ("bvq_now", "bvq_st", "bvq_enc_l", "bvq_enc_r", "bvq_dir_l", "bvq_dir_r", "bvq_next_us", "bvq_decide_cycles",
         "bvq_cycles_decide", "bvq_cycles_tick", "bvq_due", "bvq_nv")


@dataclass
class Item:
    symbol: str
    kind: str  #: Q-table | LUT | other tables | controller state | code
    size: int
    where: str  #: flash | RAM


@dataclass
class Footprint:
    target: str
    measured: bool
    items: list[Item] = field(default_factory=list)
    flash_total: int | None = None
    ram_total: int | None = None
    elf: str = ""
    timing: list["Budget"] = field(default_factory=list)  #: the time budgets, when a sketch run measured them

    @property
    def controller(self) -> int:
        return sum(i.size for i in self.items if i.kind != "code")

    def budgets(self) -> list["Budget"]:
        """Each byte budget with what the build uses of it: the controller's 1 kB, and, measured,
        static RAM (the MCU's less the stack reserve) and flash."""
        mcu = get_board(self.target).mcu
        out = [Budget("controller", self.controller, LIMIT, "B")]
        if self.ram_total is not None and mcu is not None and mcu.ram_bytes > mcu.stack_reserve:
            out.append(Budget(f"static RAM (of {mcu.ram_bytes} B, {mcu.stack_reserve} B kept for the stack)",
                              self.ram_total, mcu.ram_bytes - mcu.stack_reserve, "B"))
        if self.flash_total is not None and mcu is not None:
            out.append(Budget("flash", self.flash_total, mcu.flash_bytes, "B"))
        return out + self.timing

    def problems(self) -> list[str]:
        """Every budget the build breaks or leaves less than :data:`HEADROOM` of, each a line
        naming the board and the limit."""
        board = get_board(self.target)
        out = []
        if self.controller > LIMIT:
            out.append(f"{board.name}: controller uses {self.controller} B, over the {LIMIT} B budget")
        out += [f"{board.name}: {b.name} {b.used} of {b.limit} {b.unit} "
                + (f"leaves {100 * b.spare:.1f} % spare, under the {100 * HEADROOM:.0f} % headroom" if b.spare >= 0
                   else "is over the budget")
                for b in self.budgets() if b.spare < HEADROOM and (b.spare >= 0 or b in self.timing)]
        if board.tables_in_flash:
            out += [f"{board.name}: {i.symbol} ({i.kind}) is in RAM: tables must stay in flash (PROGMEM)"
                    for i in self.items if i.kind not in ("controller state", "code") and i.where == "RAM"]
        mcu = board.mcu
        if self.ram_total is not None and mcu is not None and self.ram_total + mcu.stack_reserve > mcu.ram_bytes:
            out.append(f"{board.name}: {self.ram_total} B of static RAM leaves less than the {mcu.stack_reserve} B "
                       f"stack reserve of its {mcu.ram_bytes} B")
        if self.flash_total is not None and mcu is not None and self.flash_total > mcu.flash_bytes:
            out.append(f"{board.name}: {self.flash_total} B of program is over its {mcu.flash_bytes} B of flash")
        return out


@dataclass(frozen=True)
class Budget:
    """One budget: ``used`` of ``limit`` (bytes, or cycles for a time budget)."""

    name: str
    used: int
    limit: int
    unit: str

    @property
    def spare(self) -> float:
        """The share of the limit left, negative when over."""
        return (self.limit - self.used) / self.limit

    def line(self) -> str:
        flag = "OVER" if self.spare < 0 else "ok" if self.spare >= HEADROOM else f"UNDER {100 * HEADROOM:.0f} % SPARE"
        return f"  {self.name}: {self.used:,} of {self.limit:,} {self.unit}, {100 * self.spare:.1f} % spare ({flag})"


def _base(name: str) -> str:
    """Strip C++ mangling of file statics (``_ZL11bvq_heading``) and LTO suffixes."""
    if name.startswith("_ZL"):
        digits = "".join(c for c in name[3:] if c.isdigit())
        name = name[3 + len(digits):][: int(digits)] if digits else name
    return name.split(".", 1)[0]


def read_elf(elf: Path, target: str) -> Footprint:
    fp = Footprint(target, True, elf=str(elf))
    with open(elf, "rb") as fh:
        ef = ELFFile(fh)
        ram_lo = get_board(target).mcu.ram_base
        flash = ram = 0
        for sec in ef.iter_sections():
            if not sec["sh_flags"] & SH_FLAGS.SHF_ALLOC or sec["sh_size"] == 0:
                continue
            in_ram = sec["sh_addr"] >= ram_lo
            if sec["sh_type"] != "SHT_NOBITS":
                flash += sec["sh_size"]  # code, tables, and the .data image
            if in_ram:
                ram += sec["sh_size"]
        fp.flash_total, fp.ram_total = flash, ram
        seen = set()
        for s in ef.get_section_by_name(".symtab").iter_symbols():
            base = _base(s.name)
            if not base.startswith("bvq_") or s["st_size"] == 0 or (base, s["st_value"]) in seen:
                continue
            seen.add((base, s["st_value"]))
            where = "RAM" if s["st_value"] >= ram_lo else "flash"
            if s["st_info"]["type"] == "STT_FUNC":
                if base.startswith(CODE):
                    fp.items.append(Item(base, "code", s["st_size"], where))
            elif base in TABLES:
                fp.items.append(Item(base, TABLES[base], s["st_size"], where))
            elif base in STATE:
                fp.items.append(Item(base, "controller state", s["st_size"], where))
    return fp


def lut_items(p, right: bool, every: int) -> list[Item]:
    """One sensor's LUT: its knots, or (``every`` > 0: an online board's, where the steps fit
    bytes) its anchors and byte steps (:func:`bvq.codegen.core.lut_context`)."""
    name = "bvq_lut_r" if right else "bvq_lut"
    knots = lut_span(p, right)["knots"]
    if not lut_context(p, every)["lut_compact"]:
        return [Item(name, "LUT", 2 * len(knots), "flash")]
    return [Item(name, "LUT", 2 * len(knots[::every]), "flash"), Item(name + "_d", "LUT", len(knots) - 1, "flash")]


def computed(policy: pf.Policy, board: Board, online: bool = False, trim: bool = False,
             floor: bool = False, robot: RobotProfile | None = None) -> Footprint:
    """Sizes from the pipeline alone, when no compiler is at hand: the tables exactly, the
    state as the C structs lay out on the board's MCU (members at their natural alignment up
    to its int, as gcc lays them out); ``online``: with the learner and its store's state;
    ``trim``: and the wheel trim; ``floor``: and the Sharp floor."""
    robot = robot or trained_for(policy)  # its Sharps' curves: a second LUT when they differ
    p = unit_pipeline(policy.pipeline(board.target), robot)
    kind = on_board(robot, board.name).encoders.kind  # the ATtiny85 counts none
    every = board.online_lut_every if online else 0
    fp = Footprint(board.name, False)
    fp.items = [
        Item("bvq_q", "Q-table", p.n_states * p.n_actions, "flash"),
        *lut_items(p, False, every),
        Item("bvq_sin_t", "odometry tables", 2 * len(trig.SIN_Q14), "flash"),
        Item("bvq_atan_a", "odometry tables", 2 * len(trig.ATAN_BAM[::ATAN_EVERY]), "flash"),
        Item("bvq_atan_d", "odometry tables", len(trig.ATAN_BAM) - 1, "flash"),
    ]
    if len(set(p.duties)) > 1:  # one pair for every action is two constants in the C
        fp.items.append(Item("bvq_duties", "other tables", 4 * p.n_actions, "flash"))
    if p.lut_right:
        fp.items += lut_items(p, True, every)
    if p.goal_q:
        fp.items.append(Item("bvq_goal_k", "other tables", p.n_actions, "flash"))
    a = board.mcu.int_bytes
    decision = (2, 2, 2, 1, 2, 2)
    tick = (4,) + (2,) * 8 + (1,) * 5 + (decision,) + (2, 2)
    odo = (4, 4, 4, 4, 2, 2, 2, 2)
    last = (2, 2) if kind == "none" or not online else ()  # the duties driven last: the open-loop odometry's
    state = (odo, *last, 1, 1) + ((1, 1) if p.memory else ()) + ((1, 1) if p.decision_ticks > 1 or online else ())
    if online and trim:  # bvq_trim_t: t, four leaky sums, the window's start counts and duty sums
        state += ((2,) * 9,)
    if online:  # bvq_learn_t: the table, rng, updates, r, s, d, a, contact, paused, due
        state += ((2,) * (p.n_states * p.n_actions) + (4, 4, 4, 2, 2, 1, 1, 1, 1),)
    if online and floor:  # bvq_floor_t: f and c, both sides, after the learner
        state += ((1, 1, 1, 1),)
    fp.items += [Item("bvq_now", "controller state", struct_size(tick, a), "RAM"),
                 Item("bvq_st", "controller state", struct_size(state, a), "RAM")]
    if kind != "none" and not board.counts_in_timers:
        fp.items += [Item(f"bvq_enc_{s}", "controller state", 2, "RAM") for s in "lr"]
    if kind == "single":
        fp.items += [Item(f"bvq_dir_{s}", "controller state", 1, "RAM") for s in "lr"]
    fp.items.append(Item("loop clock and cycle counts", "controller state", 6 if a == 1 else 9, "RAM"))
    if online:  # bvq_nv_t: six u16 and four u8
        fp.items.append(Item("bvq_nv", "controller state", struct_size((2,) * 6 + (1,) * 4, a), "RAM"))
    return fp


def struct_size(members: tuple, align: int) -> int:
    """The size of a C struct of scalar sizes and nested structs (tuples) on an MCU whose
    scalars align to their size up to ``align`` (1 on AVR: packed).

    >>> struct_size((4, 2, 1), 4), struct_size((4, 2, 1), 1), struct_size((1, (2, 1)), 4)
    (8, 7, 6)
    """
    def walk(m) -> tuple[int, int]:
        if isinstance(m, int):
            return m, min(m, align)
        off, most = 0, 1
        for x in m:
            size, al = walk(x)
            off = -(-off // al) * al + size
            most = max(most, al)
        return -(-off // most) * most, most

    return walk(members)[0]


def measure(policy: pf.Policy, target: str, work: Path | None = None, opts: ExportOptions | None = None) -> Footprint:
    board = get_board(target)
    if board.build is None:
        raise BvqError(f"{board.name} has no build of its own to measure (choose a board with firmware)")
    opts = opts or ExportOptions()
    if tools.missing(*board.build.tools):
        on = opts.online
        trim = on is not None and trim_for(policy, on, opts.robot, board.target.pwm_max) is not None
        return computed(policy, board, on is not None, trim, on is not None and on.floor, opts.robot)
    with tempfile.TemporaryDirectory(prefix="bvq-fp-") as tmp:
        w = Path(work or tmp)
        out = w / f"export-{target}"
        export(policy, target, out, opts, force=True)
        return read_elf(firmware.build(board, out, opts.name, w / "build"), target)


def timing_budgets(ticks: Sequence, mhz: float, online: bool) -> list[Budget]:
    """The time budgets of a sketch run in simavr (``bvq.verify.sketch.run_sketch``'s ticks), in
    cycles at ``mhz``: the longest whole tick, the longest tick of its own, the longest timed decision."""
    what, top = ("decide + update + choice + duty + trim", DECIDE_ONLINE_US) if online else ("bvq_decide", DECIDE_US)
    return [Budget(f"whole tick (<= {TICK_US} us)", max(t.tick_cycles for t in ticks), round(TICK_US * mhz), "cycles"),
            Budget(f"the tick's own CPU time (<= {TICK_CPU_US} us)", max(t.tick_cycles - t.tick_isr_cycles for t in ticks),
                   round(TICK_CPU_US * mhz), "cycles"),
            Budget(f"{what} (<= {top} us)", max(t.decide_cycles for t in ticks), round(top * mhz), "cycles")]


def measure_timing(policy: pf.Policy, target: str, work: Path, opts: ExportOptions | None = None) -> list[Budget]:
    """Run the board's sketch in simavr (its scenario's ticks, :mod:`bvq.verify.sketch`) for the time budgets."""
    board = get_board(target)
    if board not in sketch.sketch_boards():
        raise BvqError(f"{board.name}: no sketch that simavr runs, so no time budgets (choose an AVR board)")
    opts = opts or ExportOptions()
    ticks, _ = sketch.run_sketch(policy, work, robot=opts.robot or trained_for(policy), board=board.name,
                                 online=opts.online)
    return timing_budgets(ticks, board.target.f_cpu_hz / 1e6, opts.online is not None)


def report(fp: Footprint) -> str:
    tag = "measured from " + Path(fp.elf).name if fp.measured else "computed, NOT MEASURED (no compiler)"
    lines = [f"footprint {fp.target} ({tag})", f"  {'symbol':<20} {'kind':<17} {'where':<6} {'bytes':>6}"]
    for i in sorted(fp.items, key=lambda x: (x.kind == "code", x.kind, x.symbol)):
        lines.append(f"  {i.symbol:<20} {i.kind:<17} {i.where:<6} {i.size:>6}")
    fl = sum(i.size for i in fp.items if i.kind != "code" and i.where == "flash")
    rm = sum(i.size for i in fp.items if i.kind != "code" and i.where == "RAM")
    lines.append(f"  controller: {fp.controller} B ({fl} flash + {rm} RAM) of the {LIMIT} B budget")
    code = sum(i.size for i in fp.items if i.kind == "code")
    if fp.measured:
        lines.append(f"  decision code outside the budget: {code} B flash (functions not inlined by the build)")
        lines.append(f"  whole firmware: {fp.flash_total} B flash, {fp.ram_total} B RAM (static)")
    lines.append(f"budgets (>= {100 * HEADROOM:.0f} % spare required):")
    lines += [b.line() for b in fp.budgets()]
    return "\n".join(lines)
