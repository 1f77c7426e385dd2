"""The AVR sketch's background ADC and its timing in simavr (bvq/verify/sketch.py): the tick reads
the latest pair the ADC interrupt kept, not samples of its own; the tick's own CPU time; the ADC
interrupt's cycles; and the decision's cycle count, which no interrupt may enter."""

from __future__ import annotations

import pytest
from helpers import random_policy
from toolchain import require, require_file

from bvq.boards import get_board
from bvq.pipeline.defaults import resolve_policy
from bvq.pipeline.policy import load
from bvq.robot import trained_for
from bvq.verify import sketch

pytestmark = pytest.mark.toolchain

MEGA = get_board("arduino-mega")
MHZ = MEGA.target.f_cpu_hz // 1_000_000


def _need_sketch():
    require("arduino-builder", "avr-gcc", "gcc")
    require_file("/usr/share/arduino/hardware/arduino/avr/platform.txt", "arduino-core-avr")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")


def _code(mv: int) -> int:
    return min(1023, mv * 1023 // sketch.SIMAVR_AVCC_MV)


def _first_ticks(ticks):
    """(code read, code of this step's voltage, code of the step before's) for each channel of
    the first tick of every step whose voltage on that channel changed."""
    out, k, prev = [], 0, None
    for s in sketch.SCENARIO:
        t = ticks[k]
        if prev is not None:
            for ch, (mv, was) in enumerate(zip((s.mv_l, s.mv_r), (prev.mv_l, prev.mv_r))):
                if _code(mv) != _code(was):
                    out.append((t.adc[ch], _code(mv), _code(was)))
        prev, k = s, k + s.ticks
    return out


@pytest.mark.parametrize("board", [b.name for b in sketch.sketch_boards() if b.name != "arduino-nano"])
def test_the_tick_reads_the_pair_the_adc_interrupt_kept(tmp_path, board):
    """Voltages that reach the ADC 0.5 ms before a tick are read by it (the documented bound on
    a sample's age in simavr: four conversions); 50 us before, most are not: the tick reads what
    the interrupt converted earlier, not a conversion of its own (which would see every one)."""
    _need_sketch()
    pol = random_policy(seed=5)
    early, _ = sketch.run_sketch(pol, tmp_path / "early", board=board, lead_cycles=500 * MHZ)
    late, _ = sketch.run_sketch(pol, tmp_path / "late", board=board, lead_cycles=50 * MHZ)
    assert all(t.ok for t in early) and all(t.ok for t in late)
    seen_early = _first_ticks(early)
    assert len(seen_early) >= 15 and all(read == new for read, new, _ in seen_early), seen_early
    seen_late = _first_ticks(late)
    old = sum(read == was for read, _, was in seen_late)
    assert all(read in (new, was) for read, new, was in seen_late), seen_late
    assert old >= 0.6 * len(seen_late), seen_late


@pytest.mark.parametrize("board", [b.name for b in sketch.sketch_boards() if b.name != "arduino-nano"])
def test_tick_cpu_time_and_the_adc_interrupt(tmp_path, board):
    """The shipped policy's tick without the ADC wait, its own CPU time (interrupts that landed in
    it taken out) printed against the 100 us target; the ADC interrupt runs about every 108 us and
    its cycles are stated; no interrupt runs inside the timed decision, so the sketch's own count
    is simavr's plus the fixed cost of the timer reads and marks on every tick."""
    _need_sketch()
    pol = load(resolve_policy(None))
    ticks, _ = sketch.run_sketch(pol, tmp_path, robot=trained_for(pol), board=board)
    assert ticks and all(t.ok for t in ticks)
    own = [t.tick_cycles - t.tick_isr_cycles for t in ticks]
    adc = sum(t.adc_isr_total for t in ticks) / sum(t.adc_isr_count for t in ticks)
    per_tick = sum(t.adc_isr_count for t in ticks[1:]) / (len(ticks) - 1)
    print(f"\n{board}: tick's own CPU time {min(own)}-{max(own)} cycles ({min(own) / MHZ:.0f}-{max(own) / MHZ:.0f}"
          f" us; target 100 us); ADC interrupt {adc:.1f} cycles a conversion (longest "
          f"{max(t.adc_isr_max for t in ticks)}), {per_tick:.1f} a tick")
    assert max(own) <= 150 * MHZ  # was 263-281 us with the two conversions waited for in the tick
    assert 30 < adc < 80 and max(t.adc_isr_max for t in ticks) < 80
    assert 170 <= per_tick <= 195  # 20 ms / (13 ADC clocks at 125 kHz + the interrupt's restart)
    assert any(t.tick_isr_cycles for t in ticks)  # the interrupt runs during ticks, outside the decision
    assert all(t.decide_isr_count == 0 and t.decide_isr_cycles == 0 for t in ticks)
    assert {t.board_cycles - t.decide_cycles for t in ticks} == {6}
