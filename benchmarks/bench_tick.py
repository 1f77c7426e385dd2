"""The AVR sketch's tick in simavr: CPU cycles of the whole tick, of bvq_decide(), and of the
ADC interrupt, for the shipped policy on every simavr core (ATmega2560, ATmega328P).

    python benchmarks/bench_tick.py [--tree DIR] [--online]

It exports, builds (arduino-builder) and runs the sketch through ``bvq.verify.sketch.run_sketch``
(the scenario ``bvq verify`` runs: 61 ticks of Sharp voltages, encoder edges, both rails, a drive
to the goal); simavr counts the cycles exactly between the sketch's GPIOR0 marks. ``--tree DIR``
imports bvq from another checkout first (``git worktree add /tmp/before COMMIT``), so the same
command measures an older firmware: fields that tree's harness does not report print as "-".

Printed per core: the tick (marks 1 -> 4) with whatever interrupts landed in it, the tick's own
CPU time (the same less the cycles spent in interrupts inside it), bvq_decide() (marks 2 -> 3),
and the ADC interrupt's cycles per conversion (vector to the end of its reti; the hardware's
4-5 cycles of entry come before) and its share of the CPU.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path


def _span(xs) -> str:
    xs = [x for x in xs if x is not None]
    return f"{min(xs)}-{max(xs)}" if xs else "-"


def _us(xs, mhz) -> str:
    xs = [x for x in xs if x is not None]
    return f"{min(xs) / mhz:.0f}-{max(xs) / mhz:.0f} us" if xs else "-"


def report(board, ticks) -> list[str]:
    """The lines for one core's run."""
    mhz = board.target.f_cpu_hz / 1e6
    whole = [t.tick_cycles for t in ticks]
    own = [t.tick_cycles - t.tick_isr_cycles if hasattr(t, "tick_isr_cycles") else None for t in ticks]
    dec = [t.decide_cycles for t in ticks]
    adc = [getattr(t, "adc_isr_max", None) or None for t in ticks]
    lines = [f"{board.name} ({board.emulator.mcu}, {mhz:.0f} MHz), {len(ticks)} ticks, "
             f"all ok: {all(t.ok for t in ticks)}",
             f"  whole tick, interrupts included : {_span(whole)} cycles ({_us(whole, mhz)})",
             f"  whole tick, its own CPU time    : {_span(own)} cycles ({_us(own, mhz)})",
             f"  bvq_decide()                    : {_span(dec)} cycles"]
    if any(adc):
        n = sum(t.adc_isr_count for t in ticks)
        cyc = sum(t.adc_isr_total for t in ticks)
        per = cyc / n
        period = sum(t.period_cycles for t in ticks)
        lines.append(f"  ADC interrupt per conversion    : {_span(adc)} cycles, mean {per:.1f}; "
                     f"{n / len(ticks):.1f} conversions a tick, {100 * cyc / period:.2f} % of the CPU")
    return lines


def sketch_runs(argv=None, before=None):
    """Parse ``--tree``/``--online``/``--policy``, import that checkout's bvq and yield (board, ticks,
    elf) for the policy's sketch (default: the shipped one, with the robot it was trained for) on
    each simavr core; ``before(board, work)`` runs before each sketch
    (benchmarks/bench_tick_stages.py sets its profile file there)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tree", help="import bvq from this checkout (an older commit's worktree)")
    ap.add_argument("--online", action="store_true", help="the online-learning sketch")
    ap.add_argument("--policy", help="a policy file (its own robot, e.g. an envelope study's policies/R.json)")
    a = ap.parse_args(argv)
    sys.path.insert(0, a.tree or os.path.join(os.path.dirname(__file__), ".."))
    # imported here: --tree decides which checkout's bvq they come from
    from bvq.codegen.online import OnlineOptions
    from bvq.pipeline import policy as pf
    from bvq.pipeline.defaults import resolve_policy
    from bvq.robot import trained_for
    from bvq.verify import sketch

    import bvq
    print(f"bvq from {Path(bvq.__file__).parent}")
    pol = pf.load(resolve_policy(a.policy))
    seen = set()
    with tempfile.TemporaryDirectory() as d:
        for b in sketch.sketch_boards():
            if b.emulator.mcu in seen:
                continue
            seen.add(b.emulator.mcu)
            if before:
                before(b, Path(d))
            ticks, elf = sketch.run_sketch(pol, Path(d) / b.name, robot=trained_for(pol), board=b.name,
                                           online=OnlineOptions() if a.online else None)
            yield b, ticks, elf


def main() -> None:
    for b, ticks, _ in sketch_runs():
        print("\n".join(report(b, ticks)))

if __name__ == "__main__":
    main()
