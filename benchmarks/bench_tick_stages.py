"""Where the AVR sketch's tick spends its cycles, stage by stage, in simavr.

    python benchmarks/bench_tick_stages.py [--tree DIR] [--online]

Runs the sketch as ``benchmarks/bench_tick.py`` does (``bvq.verify.sketch.run_sketch``: ``bvq
verify``'s 61-tick scenario, every tick checked against the twin) with ``BVQ_PCS`` set, so the
harness (``bvq/verify/harness/simavr_sketch.c``) charges every cycle the sketch spends between the
tick's marks 1 and 4 outside interrupts to its instruction's address; each address is named by the
ELF's symbol around it (``avr-nm``; the build is LTO, so a stage is its function, inlined helpers
included) and the symbols by stage. Prints the tick's own cycles (min-max) and each stage's mean
cycles a tick on every simavr core. ``--tree DIR`` imports bvq from another checkout (its harness
needs the ``BVQ_PCS`` lines: copy this tree's ``simavr_sketch.c`` in).
"""

from __future__ import annotations

import bisect
import os
import subprocess
from collections import defaultdict
from pathlib import Path

from bench_tick import sketch_runs  # the same runs, --tree and --online as bench_tick.py

#: the stage of each symbol, by prefix (LTO's clones keep the name before the dot)
STAGES = (("bvq_sense_motion", "odometry, bearing, arrival"), ("bvq_odo_", "odometry, bearing, arrival"),
          ("bvq_atan2", "odometry, bearing, arrival"), ("bvq_sin_q14", "odometry, bearing, arrival"),
          ("bvq_octant", "odometry, bearing, arrival"), ("bvq_ratio12", "odometry, bearing, arrival"),
          ("bvq_sense_learn", "the learner's half (online)"), ("bvq_sense_guard", "rail guard, memory"),
          ("bvq_decide", "bvq_decide"), ("decide(", "the timed call around bvq_decide"),
          ("bvq_settle", "bvq_settle"), ("__", "libgcc helpers (multiplies)"))


def stage_of(symbol: str) -> str:
    return next((s for prefix, s in STAGES if symbol.startswith(prefix)), "the sketch: inputs, hooks, pins")


def symbols(elf: Path) -> tuple[list[int], list[tuple[int, int, str]]]:
    out = subprocess.run(["avr-nm", "-n", "-S", "-C", str(elf)], check=True, capture_output=True, text=True).stdout
    syms = []
    for line in out.splitlines():
        p = line.split(maxsplit=3)
        if len(p) == 4 and p[2] in "tTW":
            syms.append((int(p[0], 16), int(p[1], 16), p[3]))
    return [s[0] for s in syms], syms


def by_stage(elf: Path, pcs: Path, n_ticks: int) -> dict[str, float]:
    """Mean cycles a tick of each stage."""
    starts, syms = symbols(elf)
    out: dict[str, float] = defaultdict(float)
    for line in pcs.read_text().splitlines():
        pc, cycles, _ = (int(x) for x in line.split())
        i = bisect.bisect_right(starts, pc) - 1
        name = syms[i][2] if i >= 0 and pc < syms[i][0] + syms[i][1] else "?"
        out[stage_of(name)] += cycles / n_ticks
    return dict(out)


def main() -> None:
    def profile_to(board, work: Path) -> None:
        os.environ["BVQ_PCS"] = str(work / f"{board.emulator.mcu}.pcs")

    for b, ticks, elf in sketch_runs(before=profile_to):
        own = [t.tick_cycles - t.tick_isr_cycles for t in ticks]
        print(f"{b.name} ({b.emulator.mcu}), {len(ticks)} ticks, all ok: {all(t.ok for t in ticks)}; "
              f"the tick's own cycles {min(own)}-{max(own)}, mean {sum(own) / len(own):.1f}")
        stages = by_stage(elf, Path(os.environ["BVQ_PCS"]), len(ticks))
        for name, c in sorted(stages.items(), key=lambda x: -x[1]):
            print(f"  {name:<36} {c:8.1f}")
        print(f"  {'sum (interrupt entries left out)':<36} {sum(stages.values()):8.1f}")

if __name__ == "__main__":
    main()
