"""``bvq verify``: the generated C against the Python reference, bit for bit, on every compiler.

Checks, each a row of the summary:

1. the array shortcut (:mod:`bvq.verify.expected`) against ``reference.decide`` call by call;
2. host gcc, 10-bit pipeline: every ADC pair x two angles per bearing sector (the first and
   last of the sector) x every flag value the encoder reads, plus all 65,536 bearings on a few
   ADC pairs;
3. host gcc, 12-bit pipeline: >= 10^6 random vectors plus every boundary combination;
4. avr-gcc for the ATmega2560, run in simavr: boundaries plus random, >= 10,000 vectors, with
   the cycles of every ``bvq_decide()`` call;
5. arm-none-eabi-gcc for the Cortex-M3, run in qemu-system-arm: the same kind of set.

"Boundaries" are the ADC codes where any stage changes its output (a LUT knot, a distance-bin
edge, the reflex range, the rails), with their neighbours, crossed with the sector edges: the
full cross product on the host, and on the emulators every boundary code on each side against
a rotating partner (:func:`edge_vectors`), which meets every edge at a hundredth of the cost.
"""

from __future__ import annotations

import struct
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from bvq.boards import BARE_CORE, Board, all_boards
from bvq.codegen.export import ExportOptions, render_files
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.quantize import quantize
from bvq.pipeline.spec import Pipeline
from bvq.pipeline.targets import Target
from bvq.verify import tools
from bvq.verify.expected import RECORD, Shortcut, compare, random_vectors, self_check


#: ADC widths whose every (left, right) pair host gcc checks; wider ones get boundaries + random
FULL_GRID_BITS = 10


@dataclass
class Row:
    check: str
    target: str
    vectors: int = 0
    mismatches: int = 0
    status: str = "ok"  #: ok | FAIL | skipped
    note: str = ""
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Sizes:
    """How much of the domain each check covers (``bvq verify`` uses the defaults)."""

    full_grid_10bit: bool = True
    random_host: int = 1_000_000
    random_emulated: int = 10_000  #: per emulated MCU (simavr, QEMU)
    self_check: int = 50_000
    seed: int = 0


# ---------------------------------------------------------------- input sets

def flag_values(p: Pipeline) -> list[int]:
    return [0, 1] if any(f.kind == "contact" for f in p.encoder.features) else [0]


def bearing_edges(p: Pipeline) -> list[int]:
    """First and last angle of every sector of every bearing feature (just 0 without one)."""
    out = {0}
    for f in p.encoder.features:
        if f.kind == "bearing":
            w = 65536 // f.sectors
            for k in range(f.sectors):
                lo = (k * w - w // 2) & 0xFFFF
                out.update((lo, (lo + w - 1) & 0xFFFF))
    return sorted(out)


def boundary_codes(p: Pipeline, mm: np.ndarray) -> list[int]:
    """ADC codes where a stage's output changes, each with its neighbours, plus the rails."""
    top = p.target.adc_max
    codes = {0, 1, top - 1, top}
    for k in range(65):
        c = k << p.lut_shift
        codes.update(x for x in (c - 1, c, c + 1) if 0 <= x <= top)
    edges = {e for f in p.encoder.features for e in f.edges}
    if p.reflex_gain_q8:
        edges.add(p.reflex_range_mm)
    for c in range(top):
        a, b = int(mm[c]), int(mm[c + 1])
        if any(min(a, b) < e <= max(a, b) for e in edges):
            codes.update((c, c + 1))
    return sorted(codes)


def boundary_vectors(p: Pipeline, mm: np.ndarray) -> np.ndarray:
    codes = boundary_codes(p, mm)
    bears, flags = bearing_edges(p), flag_values(p)
    grid = np.array(np.meshgrid(codes, codes, bears, flags, indexing="ij")).reshape(4, -1).T
    return grid.astype(np.int64)


def edge_vectors(p: Pipeline, mm: np.ndarray) -> np.ndarray:
    """Each boundary code on each side, against a rotating partner boundary code, at every
    sector edge and flag value: every edge is met, in ~1/100 of the full cross product."""
    codes = boundary_codes(p, mm)
    out = []
    for i, c in enumerate(codes):
        for j, b in enumerate(bearing_edges(p)):
            partner = codes[(i * 7 + j * 13 + 1) % len(codes)]
            for f in flag_values(p):
                out += [(c, partner, b, f), (partner, c, b, f)]
    return np.array(out, dtype=np.int64)


def mixed_vectors(p: Pipeline, sc: Shortcut, n_random: int, seed: int, cross: bool = True) -> np.ndarray:
    """Boundary vectors (full cross product, or :func:`edge_vectors`) then seeded random ones."""
    rng = np.random.default_rng(seed)
    b = boundary_vectors(p, sc.mm) if cross else edge_vectors(p, sc.mm)
    r = np.stack([rng.integers(0, p.target.adc_max + 1, n_random), rng.integers(0, p.target.adc_max + 1, n_random),
                  rng.integers(0, 65536, n_random), rng.integers(0, 256, n_random)], axis=1)
    return np.concatenate([b, r]).astype(np.int64)


def vector_file(v: np.ndarray) -> bytes:
    rec = np.zeros(len(v), dtype=[("l", "<u2"), ("r", "<u2"), ("b", "<u2"), ("f", "u1")])
    rec["l"], rec["r"], rec["b"], rec["f"] = v[:, 0], v[:, 1], v[:, 2], v[:, 3]
    return b"V" + struct.pack("<I", len(v)) + rec.tobytes()


def expect(sc: Shortcut, v: np.ndarray) -> dict[str, np.ndarray]:
    return sc.decide(v[:, 0], v[:, 1], v[:, 2], v[:, 3])


# ---------------------------------------------------------------- the checks

def _core(p: pf.Policy, board: str, work: Path) -> Path:
    """The portable core with ``board``'s ADC and PWM, written to ``work/core-<board>``."""
    d = work / f"core-{board}"
    d.mkdir(parents=True, exist_ok=True)
    files, _ = render_files(p, BARE_CORE, ExportOptions(header_target=board))
    for name, text in files.items():
        (d / name).write_text(text)
    return d


def check_shortcut(sc: Shortcut, n: int, seed: int) -> Row:
    v = [tuple(x) for x in boundary_vectors(sc.p, sc.mm)[:: max(1, len(boundary_vectors(sc.p, sc.mm)) // 5000)].tolist()]
    v += random_vectors(sc.p, n, seed)
    bad = self_check(sc, v)
    return Row("array shortcut = reference.decide", f"python {sc.p.target.adc_bits}-bit", len(v), bad,
               "ok" if bad == 0 else "FAIL")


def check_host_grid(sc: Shortcut, core: Path, work: Path) -> Row:
    """Every ADC pair x sector edges x flags, streamed from the C harness row by row."""
    p = sc.p
    exe = tools.build_host_vectors(core, work / "vectors-host10")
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
    fin, fout = work / f"{tag}.in", work / f"{tag}.out"
    fin.write_bytes(vector_file(v))
    tools.run([exe, fin, fout], what="host harness")
    got = np.fromfile(fout, dtype=RECORD)
    return _row_from(sc, v, got, "host gcc", tag)


def _row_from(sc: Shortcut, v: np.ndarray, got: np.ndarray, check: str, note: str) -> Row:
    if len(got) != len(v):
        return Row(check, sc.p.target.name, len(v), len(v), "FAIL", f"harness returned {len(got)} of {len(v)} records")
    mask = compare(expect(sc, v), got)
    bad = int(mask.sum())
    if bad:
        note += f"; first mismatch at {tuple(int(x) for x in v[int(np.argmax(mask))])}"
    return Row(check, f"{sc.p.target.name} ({sc.p.target.adc_bits}-bit)", len(v), bad, "ok" if bad == 0 else "FAIL", note)


def check_host_sampled(sc: Shortcut, core: Path, work: Path, n_random: int, seed: int, cross: bool = True) -> Row:
    exe = tools.build_host_vectors(core, work / f"vectors-host{sc.p.target.adc_bits}")
    v = mixed_vectors(sc.p, sc, n_random, seed, cross)
    row = run_vectors_host(sc, exe, v, work, f"host{sc.p.target.adc_bits}")
    row.check = "host gcc, boundaries + random"
    row.note = f"{len(v) - n_random} boundary + {n_random} random vectors" + row.note.split(f"host{sc.p.target.adc_bits}", 1)[-1]
    return row


def check_avr(sc: Shortcut, core: Path, work: Path, n_random: int, seed: int, board: Board) -> Row:
    mcu = board.emulator.mcu
    elf = tools.build_avr_core(board.core_cc, core, work / f"avr_core-{mcu}.elf")
    runner = tools.build_simavr_runner(work / "simavr_runner")
    v = mixed_vectors(sc.p, sc, n_random, seed, cross=False)
    rec = np.zeros(len(v), dtype=[("c", "u1"), ("l", "<u2"), ("r", "<u2"), ("b", "<u2"), ("f", "u1")])
    rec["c"], rec["l"], rec["r"], rec["b"], rec["f"] = 1, v[:, 0], v[:, 1], v[:, 2], v[:, 3]
    (work / "avr.in").write_bytes(rec.tobytes() + b"\0")
    tools.run([runner, "core", mcu, elf, work / "avr.in", work / "avr.out", work / "avr.cyc"], what="simavr run",
              timeout=900)
    got = np.fromfile(work / "avr.out", dtype=RECORD)
    cyc = np.fromfile(work / "avr.cyc", dtype="<u4")
    row = _row_from(sc, v, got, f"{board.core_cc.cc} -Os, simavr {mcu}", f"{len(v) - n_random} boundary + {n_random} random")
    if len(cyc):
        f = sc.p.target.f_cpu_hz / 1e6
        row.extra = {"decide_cycles_min": int(cyc.min()), "decide_cycles_max": int(cyc.max()),
                     "decide_cycles_mean": float(cyc.mean()), "mhz": f}
        row.note += (f"; bvq_decide {int(cyc.min())}-{int(cyc.max())} cycles = "
                     f"{cyc.min() / f:.1f}-{cyc.max() / f:.1f} us at {f:.0f} MHz")
    return row


def check_arm(sc: Shortcut, core: Path, work: Path, n_random: int, seed: int, board: Board) -> Row:
    machine = board.emulator.machine
    elf = tools.build_arm_vectors(board.core_cc, core, work / "arm_vectors.elf")
    v = mixed_vectors(sc.p, sc, n_random, seed, cross=False)
    (work / "vin.bin").write_bytes(vector_file(v))
    (work / "vout.bin").unlink(missing_ok=True)
    tools.run(tools.qemu_cmd(machine, elf), cwd=work, what="qemu-system-arm run", timeout=900)
    got = np.fromfile(work / "vout.bin", dtype=RECORD)
    row = _row_from(sc, v, got, f"{board.core_cc.cc} -Os, qemu {machine}", f"{len(v) - n_random} boundary + {n_random} random")
    n, per = arm_instructions(machine, elf, sc, work)
    row.extra = {"decide_instructions_mean": per, "latency_vectors": n}
    row.note += f"; bvq_decide {per:.1f} instructions (mean of {n} calls, qemu -singlestep exec trace)"
    return row


#: functions whose executed instructions make up one bvq_decide() call on the Cortex-M3
DECIDE_FUNCS = ("bvq_decide", "bvq_mm", "bvq_adc_to_mm")


def arm_instructions(machine: str, elf: Path, sc: Shortcut, work: Path, n: int = 200, seed: int = 7) -> tuple[int, float]:
    """Instructions per bvq_decide(): qemu runs one instruction per block (-singlestep) and logs
    each with its symbol (-d exec,nochain); we count the lines inside the decide functions."""
    v = mixed_vectors(sc.p, sc, n, seed)[-n:]
    (work / "vin.bin").write_bytes(vector_file(v))
    log = work / "qemu-exec.log"
    tools.run(tools.qemu_cmd(machine, elf, ["-singlestep", "-d", "exec,nochain", "-D", str(log)]), cwd=work,
              what="qemu instruction trace", timeout=600)
    count = 0
    with open(log, errors="replace") as fh:
        for line in fh:
            if line.startswith("Trace") and line.rstrip().rsplit(" ", 1)[-1] in DECIDE_FUNCS:
                count += 1
    log.unlink()
    return n, count / n


def check_aux(policy: pf.Policy, target: Target, core: Path, work: Path, seed: int) -> Row:
    """Dead reckoning over every duty pair (at 8 headings) and the rail guard on a random walk,
    C against ``pipeline/deadreckon.py`` and the guard rule."""
    from bvq.codegen.core import FAULT_TICKS, RAIL_SHIFT, CoreOptions, dr_gain
    from bvq.pipeline import deadreckon

    p = policy.pipeline(target)
    exe = work / f"aux-{target.name}"
    tools.run(["gcc", "-O2", *tools.C_WARN, "-I", core, "-o", exe, tools.HARNESS_DIR / "aux_main.c", core / "bvq_policy.c"],
              what="host gcc build (aux)")
    gain, top = dr_gain(p, CoreOptions()), p.target.pwm_max
    duty = np.arange(-top, top + 1, max(1, (2 * top + 1) // 512))
    dl, dr, hd = (a.reshape(-1) for a in np.meshgrid(duty, duty, np.arange(0, 65536, 8192) + 5, indexing="ij"))
    rec = np.zeros(len(dl), dtype=[("h", "<u2"), ("l", "<i2"), ("r", "<i2")])
    rec["h"], rec["l"], rec["r"] = hd, dl, dr
    (work / "aux-h.in").write_bytes(b"H" + struct.pack("<I", len(rec)) + rec.tobytes())
    tools.run([exe, work / "aux-h.in", work / "aux-h.out"], what="aux harness")
    got = np.fromfile(work / "aux-h.out", dtype="<u2").astype(np.int64)
    want = np.array([deadreckon.heading_step(gain, int(h), int(a), int(b)) for h, a, b in zip(hd, dl, dr)])
    bad = int((got != want).sum()) if len(got) == len(want) else len(want)
    # the guard: random walk that dwells at and near both rails
    rng = np.random.default_rng(seed)
    rail, mx = p.target.adc_max >> RAIL_SHIFT, p.target.adc_max
    choices = np.array([0, rail, rail + 1, mx // 2, mx - rail - 1, mx - rail, mx])
    walk = choices[rng.integers(0, len(choices), (20_000, 2))]
    walk = np.repeat(walk, rng.integers(1, 6, len(walk)), axis=0)
    g_in = np.zeros(len(walk), dtype=[("l", "<u2"), ("r", "<u2")])
    g_in["l"], g_in["r"] = walk[:, 0], walk[:, 1]
    (work / "aux-g.in").write_bytes(b"G" + struct.pack("<I", len(g_in)) + g_in.tobytes())
    tools.run([exe, work / "aux-g.in", work / "aux-g.out"], what="aux harness")
    g_got = np.fromfile(work / "aux-g.out", dtype="u1")
    count, g_want = 0, []
    for l, r in walk.tolist():
        at = any(a <= rail or a >= mx - rail for a in (l, r))
        count = min(count + 1, FAULT_TICKS) if at else 0
        g_want.append(int(count >= FAULT_TICKS))
    bad_g = int((g_got != np.array(g_want)).sum()) if len(g_got) == len(g_want) else len(g_want)
    n = len(want) + len(g_want)
    return Row("host gcc, dead reckoning + rail guard", f"{p.target.name} ({p.target.adc_bits}-bit)", n, bad + bad_g,
               "ok" if bad + bad_g == 0 else "FAIL",
               f"{len(want)} heading steps (duty pairs x 8 headings) + {len(g_want)}-tick guard walk")


def skipped(check: str, target: str, need: Iterable[str]) -> Row:
    return Row(check, target, status="skipped", note="not installed: " + ", ".join(need))


#: emulator kind -> the check that runs the core there
EMULATOR_CHECKS = {"simavr": check_avr, "qemu": check_arm}


def pipeline_groups() -> list[tuple[Target, tuple[Board, ...]]]:
    """Boards grouped by the ADC and PWM they decide with: one pipeline, one host check each."""
    groups: dict[tuple, list[Board]] = {}
    for b in all_boards():
        if b.target is not None:
            t = b.target
            groups.setdefault((t.adc_bits, t.vref_mv, t.pwm_max), []).append(b)
    return [(bs[0].target, tuple(bs)) for bs in groups.values()]


def emulated(boards: Sequence[Board]) -> list[Board]:
    """One board per distinct (compiler, emulator) among ``boards``: the Uno and the Nano share a core."""
    seen, out = set(), []
    for b in boards:
        if b.core_cc is not None and b.emulator is not None and (b.core_cc, b.emulator) not in seen:
            seen.add((b.core_cc, b.emulator))
            out.append(b)
    return out


def verify(policy: pf.Policy, sizes: Sizes = Sizes(), work: Path | None = None) -> list[Row]:
    """Run every check whose tools are installed, for every pipeline and emulator the registry
    has; the caller decides what a skip means."""
    q8 = quantize(policy.q).q8
    rows: list[Row] = []
    with tempfile.TemporaryDirectory(prefix="bvq-verify-") as tmp:
        work = Path(work or tmp)
        work.mkdir(parents=True, exist_ok=True)
        for k, (target, boards) in enumerate(pipeline_groups()):
            rows += verify_pipeline(policy, q8, target, boards, sizes, work, sizes.seed + k)
    return rows


def verify_pipeline(policy: pf.Policy, q8, target: Target, boards: Sequence[Board], sizes: Sizes, work: Path,
                    seed: int) -> list[Row]:
    """The rows of one pipeline: the shortcut, host gcc (the whole domain up to 10 bits), the
    stateful stages, and the core on each distinct emulated MCU."""
    sc = Shortcut(policy.pipeline(target), q8)
    rows = [check_shortcut(sc, sizes.self_check, seed)]
    core = _core(policy, boards[0].name, work)
    if m := tools.missing("gcc"):
        rows.append(skipped("host gcc", target.name, m))
    else:
        if sizes.full_grid_10bit and target.adc_bits <= FULL_GRID_BITS:
            rows.append(check_host_grid(sc, core, work))
        else:
            rows.append(check_host_sampled(sc, core, work, sizes.random_host, sizes.seed))
        rows.append(check_aux(policy, target, core, work, sizes.seed))
    for b in emulated(boards):
        what = f"{b.core_cc.cc}, {b.emulator.kind}"
        if m := tools.missing(b.core_cc.cc, *tools.EMULATOR_TOOLS[b.emulator.kind]):
            rows.append(skipped(what, b.name, m))
            continue
        rows.append(EMULATOR_CHECKS[b.emulator.kind](sc, core, work, sizes.random_emulated, sizes.seed, b))
    return rows


def table(rows: Sequence[Row]) -> str:
    head = ("check", "pipeline", "vectors", "mismatches", "status")
    body = [(r.check, r.target, f"{r.vectors:,}", f"{r.mismatches:,}", r.status) for r in rows]
    w = [max(len(x[i]) for x in [head, *body]) for i in range(5)]
    line = lambda cells: "  ".join(c.ljust(w[i]) if i < 2 or i == 4 else c.rjust(w[i]) for i, c in enumerate(cells))
    out = [line(head), line(tuple("-" * x for x in w))] + [line(b) for b in body]
    notes = [f"  {r.check} [{r.target}]: {r.note}" for r in rows if r.note]
    return "\n".join(out + ([""] + notes if notes else []))
