"""Where a ``bvq_decide()`` spends its cycles, stage by stage, on an AVR in simavr.

    python benchmarks/bench_decide.py [--policy P] [--target arduino-mega] [--random 10000]

Builds the portable core of the policy as ``bvq verify`` does (its GPIOR harness,
``bvq/verify/harness/avr_main.c``, avr-gcc with the board's core flags), feeds it the
same decision vectors as ``bvq verify``'s simavr row (every boundary code against a rotating
partner at every sector edge and flag, plus ``--random`` seeded random vectors) and checks every
answer against the Python reference (the run fails on any mismatch). ``decide_profile.c`` runs
the harness in libsimavr one instruction at a time and charges every cycle between the GPIOR0
marks (the window ``bvq verify`` counts) to the instruction's address; ``avr-addr2line -i``
names the innermost (inlined) function of each address, and the function names its stage.
Prints the window's min-max cycles and each stage's mean cycles per call.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from bvq.boards import get_board  # noqa: E402
from bvq.pipeline import policy as pf  # noqa: E402
from bvq.pipeline.defaults import DEFAULT_POLICY  # noqa: E402
from bvq.pipeline.quantize import quantize  # noqa: E402
from bvq.verify import tools  # noqa: E402
from bvq.verify.bitexact import render_core  # noqa: E402
from bvq.verify.expected import RECORD, Shortcut  # noqa: E402
from bvq.verify.runners.simavr import DECIDE  # noqa: E402
from bvq.verify.vectors import mixed_vectors, row_from  # noqa: E402

HERE = Path(__file__).resolve().parent
FUNC_HEAD = re.compile(r"^[A-Za-z_][\w \*]*?\b(\w+)\(")
#: the stage of each function of the core (prefix match, innermost inlined function first)
STAGES = (("bvq_mm", "LUT (ADC -> mm, both sides)"), ("bvq_adc_to_mm", "LUT (ADC -> mm, both sides)"),
          ("bvq_mmbin", "LUT (ADC -> mm, both sides)"),
          ("bvq_dbin", "bins + state"), ("bvq_bbin", "bins + state"), ("bvq_encode", "bins + state"),
          ("bvq_argmax", "argmax (Q row)"), ("bvq_cut", "reflex cuts"), ("bvq_less", "duty clamp"),
          ("bvq_goal_w", "goal bias"), ("bvq_turn", "goal bias"), ("bvq_duty", "duty table"),
          ("bvq_decide", "bvq_decide itself (entry, stores, return)"),
          ("decision", "harness (the call and its arguments)"), ("__", "libgcc helpers"))


def stage_of(func: str) -> str:
    return next((s for prefix, s in STAGES if func.startswith(prefix)), func)


def profile(policy: pf.Policy, board_name: str, n_random: int, work: Path,
            core: Path | None = None) -> tuple[np.ndarray, dict[str, float], int]:
    """(cycles of every call, mean cycles per call by stage, mismatches against the reference);
    ``core``: an already rendered (or hand-edited) core folder instead of the policy's export."""
    board = get_board(board_name)
    target = board.target
    sc = Shortcut(policy.pipeline(target), quantize(policy.q).q8)
    core = core or render_core(policy, board.name, work)
    elf = work / "core.elf"  # build_avr_core's command with -g (which leaves the code as it is) for addr2line
    cc = board.core_cc
    tools.run([cc.cc, *cc.flags, *tools.C_WARN, "-g", "-I", core, "-o", elf, tools.HARNESS_DIR / "avr_main.c",
               *tools.core_sources(core)], what=f"{cc.cc} build")
    prof = work / "decide_profile"
    tools.run(["gcc", "-O2", "-Wall", "-Wextra", "-Werror", "-o", prof, HERE / "decide_profile.c", "-lsimavr"],
              what="decide_profile build")
    v = mixed_vectors(sc.p, sc, n_random, 0, cross=False)
    rec = np.zeros(len(v), dtype=[("c", "u1"), ("l", "<u2"), ("r", "<u2"), ("b", "<u2"), ("f", "u1")])
    rec["c"], rec["l"], rec["r"], rec["b"], rec["f"] = DECIDE, v[:, 0], v[:, 1], v[:, 2], v[:, 3]
    (work / "in.bin").write_bytes(rec.tobytes() + b"\0")
    files = [work / n for n in ("in.bin", "out.bin", "cyc.bin", "pcs.txt")]
    tools.run([prof, board.emulator.mcu, elf, *files], what="simavr profile", timeout=1800)
    got = np.frombuffer(files[1].read_bytes(), dtype=RECORD)
    bad = row_from(sc, v, got, "profile", "").mismatches
    cycles = np.fromfile(files[2], dtype="<u4")
    pcs = [tuple(int(x) for x in line.split()) for line in files[3].read_text().splitlines()]
    names = addr_functions(elf, [pc for pc, _, _ in pcs])
    by_stage: dict[str, float] = defaultdict(float)
    for (pc, cost, _), func in zip(pcs, names):
        by_stage[stage_of(func)] += cost / len(cycles)
    return cycles, dict(by_stage), bad


def addr_functions(elf: Path, addrs: list[int]) -> list[str]:
    """The function whose source holds each address's line (``avr-addr2line``: avr-gcc 5.4 names
    the outer function of inlined code but the inlined line's own file and line, so the function
    is the one whose definition that line is in)."""
    out = subprocess.run(["avr-addr2line", "-e", str(elf), *(hex(a) for a in addrs)],
                         check=True, capture_output=True, text=True).stdout.splitlines()
    sources: dict[str, list[str]] = {}
    funcs = []
    for where in out:
        path, _, line = where.partition(":")
        if path not in sources:
            sources[path] = Path(path).read_text().splitlines() if Path(path).is_file() else []
        funcs.append(enclosing(sources[path], int(line.split()[0]) if line[:1].isdigit() else 0))
    return funcs


def enclosing(lines: list[str], line: int) -> str:
    """The name of the C function defined last at or above ``line`` (1-based), by its head at column 0."""
    for text in reversed(lines[:line]):
        m = FUNC_HEAD.match(text)
        if m:
            return m.group(1)
    return "?"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", default=None, help="policy JSON (default: the shipped one)")
    ap.add_argument("--target", default="arduino-mega", help="an AVR board (its core flags and simavr MCU)")
    ap.add_argument("--random", type=int, default=10_000, help="random vectors after the boundary ones")
    ap.add_argument("--keep", default=None, help="keep the build in this folder")
    args = ap.parse_args(argv)
    policy = pf.load(args.policy or DEFAULT_POLICY)
    with tempfile.TemporaryDirectory(prefix="bvq-bench-decide-") as tmp:
        work = Path(args.keep or tmp)
        work.mkdir(parents=True, exist_ok=True)
        cycles, stages, bad = profile(policy, args.target, args.random, work)
    mhz = get_board(args.target).target.f_cpu_hz / 1e6
    print(f"bvq_decide() on {args.target}, {len(cycles)} calls, {bad} mismatches against the reference")
    print(f"  window: {cycles.min()}-{cycles.max()} cycles ({cycles.min() / mhz:.1f}-{cycles.max() / mhz:.1f} us), "
          f"mean {cycles.mean():.1f}")
    print(f"  {'stage':<44} {'cycles/call':>11}")
    for name, c in sorted(stages.items(), key=lambda x: -x[1]):
        print(f"  {name:<44} {c:>11.1f}")
    print(f"  {'sum':<44} {sum(stages.values()):>11.1f}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
