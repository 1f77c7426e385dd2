"""``bvq verify``: the generated C against the Python reference, bit for bit, on every compiler.

Checks, each a row of the summary, for every pipeline (ADC and PWM) the registry's boards have:

1. the array shortcut (:mod:`bvq.verify.expected`) against ``reference.decide`` call by call;
2. host gcc, ``bvq_decide``: up to 10-bit ADCs every ADC pair x two angles per bearing sector
   (the first and last of the sector) x every flag value the encoder reads, plus all 65,536
   bearings on a few ADC pairs; wider ADCs >= 10^6 random vectors plus every boundary combination;
3. host gcc, the board's whole tick (:mod:`bvq.verify.sequences`): >= 10^6 random ticks;
4. on each distinct emulated MCU (:mod:`bvq.verify.runchecks` on the board's runner: avr-gcc in simavr, arm-none-eabi-gcc
   in QEMU): boundaries plus random decision vectors, >= 10,000, with the cycles of every
   ``bvq_decide()``, and >= 10,000 random ticks;

and once: ``bvq_atan2`` over every int16 pair and ``bvq_sin_q14`` over every angle
(:mod:`bvq.verify.trigcheck`).

"Boundaries" are the ADC codes where any stage changes its output (a LUT knot, a distance-bin
edge, the reflex range, the rails), with their neighbours, crossed with the sector edges: the
full cross product on the host, and on the emulators every boundary code on each side against
a rotating partner (:func:`bvq.verify.vectors.edge_vectors`), which meets every edge at a hundredth of the cost.
"""

from __future__ import annotations

import struct
import subprocess
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Sequence

import numpy as np

from bvq.boards import BARE_CORE, Board, all_boards
from bvq.codegen.export import ExportOptions, render_files
from bvq.codegen.online import OnlineOptions, floor_for, learn_params, trim_for
from bvq.pipeline.trim import TrimParams
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.actions import round_half_away
from bvq.pipeline.quantize import quantize
from bvq.pipeline.targets import Target
from bvq.robot import RobotProfile, on_board, trained_for
from bvq.robot.curve import unit_pipeline
from bvq.robot.profile import odo_params
from bvq.verify import runchecks, sequences, trigcheck
from bvq.verify.expected import RECORD, Shortcut, compare, random_vectors, self_check
from bvq.verify.rows import Row, skipped, table  # noqa: F401  (re-exported for the CLI)
from bvq.verify.runners import Runner, host_runner, runner_for
from bvq.verify.vectors import bearing_edges, boundary_vectors, flag_values, mixed_vectors


#: ADC widths whose every (left, right) pair host gcc checks; wider ones get boundaries + random
FULL_GRID_BITS = 10


@dataclass(frozen=True)
class Sizes:
    """How much of the domain each check covers (``bvq verify`` uses the defaults)."""

    full_grid_10bit: bool = True
    random_host: int = 1_000_000
    random_emulated: int = 10_000  #: per emulated MCU (simavr, QEMU)
    ticks_host: int = 1_000_000  #: random ticks through the whole tick, per pipeline
    ticks_emulated: int = 10_000
    atan2_stride: int = 1  #: every this many dx columns of the int16 x int16 domain (1: all)
    self_check: int = 50_000
    seed: int = 0


# ---------------------------------------------------------------- the checks

def render_core(p: pf.Policy, board: str, work: Path, robot: RobotProfile | None = None,
                online: OnlineOptions | None = None, tag: str = "") -> Path:
    """The portable core with ``board``'s ADC and PWM, for ``robot`` (default: the policy's),
    written to ``work/core-<board>`` (``online``: with the learner, to ``work/online<tag>-<board>``)."""
    d = work / f"{'online' + tag if online else 'core'}-{board}"
    d.mkdir(parents=True, exist_ok=True)
    robot = robot or trained_for(p)
    files, _ = render_files(p, BARE_CORE, ExportOptions(header_target=board, robot=robot, online=online))
    for name, text in files.items():
        (d / name).write_text(text)
    return d


def check_shortcut(sc: Shortcut, n: int, seed: int) -> Row:
    v = [tuple(x) for x in boundary_vectors(sc.p, sc.sides)[:: max(1, len(boundary_vectors(sc.p, sc.sides)) // 5000)].tolist()]
    v += random_vectors(sc.p, n, seed)
    bad = self_check(sc, v)
    return Row("array shortcut = reference.decide", f"python {sc.p.target.adc_bits}-bit", len(v), bad,
               "ok" if bad == 0 else "FAIL")


def check_host_grid(sc: Shortcut, exe: Path, work: Path) -> Row:
    """Every ADC pair x sector edges x flags, streamed from host gcc's vector harness ``exe`` row by row."""
    p = sc.p
    codes = list(range(p.target.adc_max + 1))
    bears, flags = bearing_edges(p), flag_values(p)
    head = b"G" + struct.pack("<I", len(codes)) + struct.pack(f"<{len(codes)}H", *codes)
    head += struct.pack("<I", len(bears)) + struct.pack(f"<{len(bears)}H", *bears)
    head += struct.pack("<I", len(flags)) + bytes(flags)
    (work / "grid.bin").write_bytes(head)
    per_row = len(codes) * len(bears) * len(flags)
    r_idx, b_idx, f_idx = (a.reshape(-1) for a in np.meshgrid(codes, bears, flags, indexing="ij"))
    bad = total = 0
    first_bad = None
    proc = subprocess.Popen([str(exe), str(work / "grid.bin"), "/dev/stdout"], stdout=subprocess.PIPE)
    try:
        for left in codes:
            raw = proc.stdout.read(per_row * RECORD.itemsize)
            if len(raw) != per_row * RECORD.itemsize:
                raise BvqError("host harness ended early")
            got = np.frombuffer(raw, dtype=RECORD)
            want = sc.decide(np.full(per_row, left), r_idx, b_idx, f_idx)
            mask = compare(want, got)
            n_bad = int(mask.sum())
            if n_bad and first_bad is None:
                i = int(np.argmax(mask))
                first_bad = (left, int(r_idx[i]), int(b_idx[i]), int(f_idx[i]))
            bad += n_bad
            total += per_row
    finally:
        proc.stdout.close()
        rc = proc.wait()
    if rc != 0:
        raise BvqError(f"host harness exited {rc}")
    # every bearing angle on a few ADC pairs: the bearing bins at all 65,536 inputs
    pairs = [(0, 0), (p.target.adc_max, p.target.adc_max), (p.target.adc_max // 3, p.target.adc_max // 5),
             (p.target.adc_max // 5, p.target.adc_max // 3)]
    sweep = np.array([(l, r, b, f) for l, r in pairs for f in flags for b in range(65536)], dtype=np.int64)
    row2 = run_vectors_host(sc, exe, sweep, work, "sweep")
    note = f"{len(codes)}x{len(codes)} ADC pairs x {len(bears)} bearings x {len(flags)} flags + {len(sweep)} bearing sweep"
    if first_bad:
        note += f"; first mismatch at (adc_l, adc_r, bearing, flags) = {first_bad}"
    return Row("host gcc, whole domain", f"{p.target.name} ({p.target.adc_bits}-bit)", total + row2.vectors,
               bad + row2.mismatches, "ok" if bad + row2.mismatches == 0 else "FAIL", note)


def run_vectors_host(sc: Shortcut, exe: Path, v: np.ndarray, work: Path, tag: str) -> Row:
    return runchecks.check_decisions(sc, v, host_runner(), None, exe, work, tag)


def check_host_sampled(sc: Shortcut, exe: Path, work: Path, n_random: int, seed: int, cross: bool = True) -> Row:
    """Boundary vectors (``cross``: their full cross product) and random ones through host gcc's ``exe``."""
    v = mixed_vectors(sc.p, sc, n_random, seed, cross)
    row = run_vectors_host(sc, exe, v, work, f"host{sc.p.target.adc_bits}")
    row.check = "host gcc, boundaries + random"
    row.note = f"{len(v) - n_random} boundary + {n_random} random vectors" + row.note.split(f"host{sc.p.target.adc_bits}", 1)[-1]
    return row


def pipeline_groups() -> list[tuple[Target, tuple[Board, ...]]]:
    """Boards grouped by the ADC and PWM they decide with: one pipeline, one host check each."""
    groups: dict[tuple, list[Board]] = {}
    for b in all_boards():
        if b.target is not None:
            t = b.target
            groups.setdefault((t.adc_bits, t.vref_mv, t.pwm_max), []).append(b)
    return [(bs[0].target, tuple(bs)) for bs in groups.values()]


def emulated_boards(boards: Sequence[Board]) -> list[Board]:
    """One board per distinct (compiler, emulator) among ``boards``: the Uno and the Nano share a core."""
    seen, out = set(), []
    for b in boards:
        if b.core_cc is not None and b.emulator is not None and (b.core_cc, b.emulator) not in seen:
            seen.add((b.core_cc, b.emulator))
            out.append(b)
    return out


def emulated_runs(boards: Sequence[Board]) -> list[tuple[Board, Runner, list[str]]]:
    """(board, its runner, what of their tools is not installed) of each of :func:`emulated_boards`."""
    return [(b, r, r.missing(b)) for b in emulated_boards(boards) for r in (runner_for(b),)]


def verify(policy: pf.Policy, sizes: Sizes = Sizes(), work: Path | None = None,
           robot: RobotProfile | None = None) -> list[Row]:
    """Run every check whose tools are installed, for every pipeline and emulator the registry
    has, for ``robot`` (default: the one the policy was trained for); the caller decides what
    a skip means."""
    q8 = quantize(policy.q).q8
    robot = robot or trained_for(policy)
    rows: list[Row] = []
    with tempfile.TemporaryDirectory(prefix="bvq-verify-") as tmp:
        work = Path(work or tmp)
        work.mkdir(parents=True, exist_ok=True)
        for k, (target, boards) in enumerate(pipeline_groups()):
            rows += verify_pipeline(policy, q8, robot, target, boards, sizes, work, sizes.seed + k)
        rows.append(check_trig(work / f"core-{pipeline_groups()[0][1][0].name}", work, sizes.atan2_stride))
    return rows


def seq_context(policy: pf.Policy, q8, robot: RobotProfile, target: Target,
                online: OnlineOptions | None = None) -> sequences.SeqContext:
    """The tick twin of one pipeline (and, with ``online``, its learner, wheel trim and Sharp floor)
    for ``robot``."""
    on = online is not None
    return sequences.SeqContext(unit_pipeline(policy.pipeline(target), robot), q8, odo_params(robot, target.pwm_max),
                                (round_half_away(robot.goal.x_mm), round_half_away(robot.goal.y_mm)), robot.name,
                                learn_params(policy, online) if on else None,
                                trim_for(policy, online, robot, target.pwm_max) if on else None,
                                floor_for(online, target) if on else None)


def verify_online_ticks(policy: pf.Policy, sizes: Sizes = Sizes(), work: Path | None = None,
                        robot: RobotProfile | None = None, online: OnlineOptions = OnlineOptions()) -> list[Row]:
    """The online-learning core's whole tick (the learner in it) against :mod:`bvq.pipeline.tick`:
    host gcc and each distinct emulated MCU, for every pipeline the registry's boards have."""
    q8 = quantize(policy.q).q8
    robot = robot or trained_for(policy)
    rows: list[Row] = []
    with tempfile.TemporaryDirectory(prefix="bvq-verify-") as tmp:
        work = Path(work or tmp)
        for k, (target, boards) in enumerate(pipeline_groups()):
            ctx = seq_context(policy, q8, robot, target, online)
            core = render_core(policy, boards[0].name, work, robot, online)
            if m := host_runner().missing():
                rows.append(skipped("host gcc, online tick sequences", target.name, m))
            else:
                exe = host_runner().program(None, core, work)
                rows.append(runchecks.check_sequences(ctx, host_runner(), None, exe, work, sizes.ticks_host, sizes.seed + k))
            for b, r, m in emulated_runs([b for b in boards if b.nv is not None]):  # the boards that learn
                if m:
                    rows.append(skipped(f"{b.core_cc.cc}, {b.emulator.kind}, online ticks", b.name, m))
                else:
                    rows.append(runchecks.check_sequences(ctx, r, b, r.program(b, core, work), work,
                                                          sizes.ticks_emulated, sizes.seed + k))
        rows += _online_variants(policy, q8, robot, sizes, work, online.floor)
    for r in rows:
        r.check = r.check.replace("tick sequences", "online tick sequences")
    return rows


#: the variants host gcc also runs (a tenth of the ticks each, on the first pipeline): the trim's
#: constants all changed (so that its clamp binds often), a table that does not learn, and only
#: the Sharp floor learning
VARIANTS = {"-trimvar": ("wheel trim constants varied", OnlineOptions(trim_params=TrimParams(1, 3, 2, 5, 40))),
            "-frozen": ("frozen table, the rest learns", OnlineOptions(table=False)),
            "-flooronly": ("only the Sharp floor learns", OnlineOptions(table=False, trim=False))}


def _online_variants(policy: pf.Policy, q8, robot: RobotProfile, sizes: Sizes, work: Path,
                     floor: bool = True) -> list[Row]:
    """:data:`VARIANTS`; without ``floor`` (a calibrated robot's), each with the floor left out
    and the floor-only one not at all."""
    target, boards = pipeline_groups()[0]
    rows = []
    for tag, (what, opts) in VARIANTS.items():
        if not floor and not opts.trim:
            continue
        opts = opts if floor else replace(opts, floor=False)
        if m := host_runner().missing():
            rows.append(skipped(f"host gcc, tick sequences ({what})", target.name, m))
            continue
        ctx = seq_context(policy, q8, robot, target, opts)
        exe = host_runner().program(None, render_core(policy, boards[0].name, work, robot, opts, tag), work)
        r = runchecks.check_sequences(ctx, host_runner(), None, exe, work, max(1, sizes.ticks_host // 10), sizes.seed)
        r.check = f"host gcc, tick sequences ({what}{'' if floor else ', no floor'})"
        rows.append(r)
    return rows


def verify_pipeline(policy: pf.Policy, q8, robot: RobotProfile, target: Target, boards: Sequence[Board],
                    sizes: Sizes, work: Path, seed: int) -> list[Row]:
    """The rows of one pipeline: the shortcut, host gcc (decisions, the whole tick), and the
    core on each distinct emulated MCU."""
    sc = Shortcut(unit_pipeline(policy.pipeline(target), robot), q8)  # each Sharp through its unit's LUT
    ctx = seq_context(policy, q8, robot, target)
    rows = [check_shortcut(sc, sizes.self_check, seed)]
    core = render_core(policy, boards[0].name, work, robot)
    if m := host_runner().missing():
        rows.append(skipped("host gcc", target.name, m))
    else:
        exe = host_runner().program(None, core, work)
        if sizes.full_grid_10bit and target.adc_bits <= FULL_GRID_BITS:
            rows.append(check_host_grid(sc, exe, work))
        else:
            rows.append(check_host_sampled(sc, exe, work, sizes.random_host, sizes.seed))
        rows.append(runchecks.check_sequences(ctx, host_runner(), None, exe, work, sizes.ticks_host, seed))
    for b, r, m in emulated_runs(boards):
        if m:
            rows.append(skipped(f"{b.core_cc.cc}, {b.emulator.kind}", b.name, m))
            continue
        v = mixed_vectors(sc.p, sc, sizes.random_emulated, sizes.seed, cross=False)
        note = f"{len(v) - sizes.random_emulated} boundary + {sizes.random_emulated} random"
        bot = on_board(robot, b.name)  # a board without encoder inputs runs its core open loop
        b_core, b_ctx = (core, ctx) if (bot, b.target) == (robot, target) else (
            render_core(policy, b.name, work, bot), seq_context(policy, q8, bot, b.target))  # forward-only: its own
        prog = r.program(b, b_core, work)
        rows.append(runchecks.check_decisions(sc, v, r, b, prog, work, note))
        rows.append(runchecks.check_sequences(b_ctx, r, b, prog, work, sizes.ticks_emulated, seed))
    return rows


def check_trig(core: Path, work: Path, stride: int) -> Row:
    """bvq_atan2 over every dy of every ``stride``-th dx (all: the whole int16 x int16 range) and
    bvq_sin_q14 over every angle, host gcc against :mod:`bvq.pipeline.trig`."""
    if m := host_runner().missing():
        return skipped("host gcc, atan2 and sin", "any", m)
    exe = host_runner().program(None, core, work)
    cols = np.arange(-32768, 32768, stride, dtype=np.int32)
    if stride > 1:  # the edges always: the clamp, and every column near the axes and the origin
        cols = np.unique(np.concatenate([cols, [-32768, -32767, 32767], np.arange(-300, 301)]))
    twin = trigcheck.self_check()
    n, bad = trigcheck.check_atan2(exe, work, cols)
    bad_sin = trigcheck.check_sin(exe, work)
    total = twin + bad + bad_sin
    note = (f"atan2 on {len(cols):,} of 65,536 dx columns x every dy{' (the whole range)' if stride == 1 else ''}, "
            f"largest error {trigcheck.worst_error(cols[:: max(1, len(cols) // 512)]):.2f} binary-angle units; "
            f"sin on all 65,536 angles; numpy twin = trig.atan2_bam on 1.36 M pairs")
    return Row("host gcc, atan2 and sin", "any", n + 65536, total, "ok" if total == 0 else "FAIL", note)
