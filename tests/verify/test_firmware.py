"""The whole firmware: every Arduino AVR board's sketch builds and drives the right registers in
simavr, the Makefile projects build, the footprint is read from the ELF for every board with a
build, the CLI ties it together."""

from dataclasses import replace

import pytest
from click.testing import CliRunner
from helpers import random_policy
from toolchain import require, require_file

from bvq.boards import all_boards
from bvq.boards.avr import MotorPins
from bvq.cli import main
from bvq.codegen.core import lut_span
from bvq.codegen.export import export
from bvq.pipeline.actions import Reflex
from bvq.pipeline.policy import save
from bvq.robot import DEFAULT
from bvq.verify import firmware, footprint, sketch


def _need_sketch():
    require("arduino-builder", "avr-gcc", "gcc")
    require_file("/usr/share/arduino/hardware/arduino/avr/platform.txt", "arduino-core-avr")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")


BUILT = [b for b in all_boards() if b.build is not None]
#: (board, variant, pins, encoders): the defaults on every sketch board with quadrature encoders;
#: L298N-style wiring (no standby) with reverse-capable actions and the reflex, a single-channel
#: encoder on the Mega (timer 5's pins) and none on the Uno (timer 2's pins, open-loop odometry)
SKETCH_RUNS = [(b.name, ("paper", "paper", None), None, "quadrature") for b in sketch.sketch_boards()] + [
    ("arduino-mega", ("side-contact", "spin-reverse", Reflex(3.0, 350)), MotorPins(44, 45, 30, 31, 32, 33, -1), "single"),
    ("arduino-uno", ("side-contact", "spin-reverse", Reflex(3.0, 350)), MotorPins(3, 11, 4, 7, 8, 12, -1), "none"),
]


@pytest.mark.toolchain
@pytest.mark.parametrize("board,variant,pins,encoders", SKETCH_RUNS, ids=lambda x: x if isinstance(x, str) else None)
def test_sketch_in_simavr_computes_what_the_twin_does(tmp_path, board, variant, pins, encoders):
    _need_sketch()
    robot = replace(DEFAULT, encoders=replace(DEFAULT.encoders, kind=encoders))
    ticks, elf = sketch.run_sketch(random_policy(*variant, seed=5), tmp_path, pins, robot=robot, board=board)
    assert len(ticks) == sum(s.ticks for s in sketch.SCENARIO)
    for t in ticks:
        assert t.enc_ok and t.twin_ok and t.pins_ok, t
    assert sum(t.fault for t in ticks) >= 4  # both rails tripped the guard and stopped the motors
    assert len({t.bearing for t in ticks}) > 10  # the odometry moved the bearing
    if encoders != "none":  # open loop, this policy's duties do not reach the goal in the scenario's ticks
        # (arrival with open-loop odometry: test_verify's open-loop tick sequences)
        assert any(t.arrived for t in ticks) and ticks[-1].arrived and ticks[-1].driven == (0, 0)  # stopped
        assert max(t.isr_count for t in ticks) >= 40  # every edge counted (enc_ok: to the count)
    if encoders == "quadrature":
        assert ticks[-1].enc[0] > 500
        isr = max(t.isr_cycles for t in ticks)
        print(f"\n{board} {encoders}: encoder interrupt {isr} cycles vector to reti")
        assert 20 < isr < 120
    # latency (required: decide <= 20 us, the whole tick with odometry and atan2 <= 300 us at 16 MHz);
    # the maximum may include a timer-0 interrupt
    if variant[0] == "paper" and variant[2] is None:  # the decide requirement is for the paper pipeline
        assert min(t.decide_cycles for t in ticks) <= 20 * 16
    assert max(t.tick_cycles for t in ticks if not t.isr_count) <= 300 * 16
    # the sketch's own cycle count (a free timer: 5, or 4 when the motors use timer 5's pins) is
    # simavr's count plus the fixed cost of the two timer reads and the marks, on every tick
    extra = {t.board_cycles - t.decide_cycles for t in ticks}
    assert len(extra) == 1 and 0 < min(extra) <= 8, extra


@pytest.mark.toolchain
@pytest.mark.parametrize("board", [b for b in BUILT if b.build.kind == "make"], ids=lambda b: b.name)
def test_makefile_projects_build(tmp_path, board):
    require(*board.build.tools)
    out = tmp_path / "stm"
    export(random_policy("paper-contact", "both-sharp", Reflex(1.0, 250)), board.name, out)
    elf = firmware.build(board, out, "bvq_robot", tmp_path / "obj")
    assert elf.is_file() and (out / "bvq_robot.hex").stat().st_size > 500  # every Makefile's image
    fp = footprint.read_elf(elf, board.name)
    assert not fp.problems()
    kinds = {i.symbol: i for i in fp.items}
    assert kinds["bvq_q"].size == 80 * 5 and kinds["bvq_q"].where == "flash"


@pytest.mark.toolchain
@pytest.mark.parametrize("board", BUILT, ids=lambda b: b.name)
def test_footprint_measured_and_budget(tmp_path, board):
    require(*board.build.tools)
    pol = random_policy()
    fp = footprint.measure(pol, board.name, tmp_path)
    assert fp.measured and not fp.problems(), fp.problems()
    by = {i.symbol: i for i in fp.items}
    assert by["bvq_q"].size == 160 and by["bvq_q"].where == "flash"
    assert by["bvq_lut"].size == 2 * len(lut_span(pol.pipeline(board.target), False)["knots"]) < 130
    assert by["bvq_lut"].where == "flash"
    assert by["bvq_now"].where == "RAM"
    assert fp.controller < 1024 and fp.flash_total > fp.controller
    assert fp.ram_total + board.mcu.stack_reserve <= board.mcu.ram_bytes
    print(f"\n{footprint.report(fp)}")
    # the computed (no compiler) table and tick-record sizes agree with the measured ones
    computed = footprint.computed(pol, board)
    comp = {i.symbol: i.size for i in computed.items}
    assert all(comp[k] == by[k].size for k in comp if k in by)
    assert computed.controller == fp.controller  # nothing counted that the board does not keep


@pytest.mark.toolchain
@pytest.mark.parametrize("board", [b for b in BUILT if b.nv is not None], ids=lambda b: b.name)
def test_the_computed_online_footprint_is_the_measured_one(tmp_path, board):
    """Without a compiler verify-footprint --online-learning computes the state's layout: it
    must come to what the built firmware keeps (learner, trim, floors; no RAM encoder counters
    on a board that counts in timers)."""
    from bvq.codegen.export import ExportOptions
    from bvq.codegen.online import OnlineOptions
    from bvq.pipeline.defaults import resolve_policy
    from bvq.pipeline.policy import load

    require(*board.build.tools)
    pol = load(resolve_policy(None))
    fp = footprint.measure(pol, board.name, tmp_path, ExportOptions(online=OnlineOptions()))
    assert fp.measured and footprint.computed(pol, board, True, True, True).controller == fp.controller


def test_footprint_flags_tables_in_ram_and_overbudget():
    fp = footprint.Footprint("arduino-mega", True, [footprint.Item("bvq_q", "Q-table", 1200, "RAM")])
    probs = fp.problems()
    assert any("budget" in p for p in probs) and any("PROGMEM" in p for p in probs)
    assert all(p.startswith("arduino-mega: ") for p in probs)


def test_footprint_flags_a_firmware_over_the_unos_ram():
    """2 KB of RAM: static data that leaves no room for the stack is refused, naming the board and the limit."""
    fp = footprint.Footprint("arduino-uno", True, [footprint.Item("bvq_q", "Q-table", 160, "flash")],
                             flash_total=9000, ram_total=1700)
    (p,) = fp.problems()
    assert p == "arduino-uno: 1700 B of static RAM leaves less than the 512 B stack reserve of its 2048 B"
    assert not footprint.Footprint("arduino-mega", True, [], flash_total=9000, ram_total=1700).problems()


def test_footprint_flags_a_budget_left_with_under_5_percent_spare():
    """Every budget needs 5 % to spare (issue 23): 973 B of the 1 kB is met but flagged, 972 B passes."""
    flash = [footprint.Item("bvq_q", "Q-table", 160, "flash")]
    tight = footprint.Footprint("arduino-mega", True, flash + [footprint.Item("bvq_st", "controller state", 813, "RAM")])
    (p,) = tight.problems()
    assert p == "arduino-mega: controller 973 of 1024 B leaves 5.0 % spare, under the 5 % headroom"
    assert "UNDER 5 % SPARE" in footprint.report(tight)
    ok = footprint.Footprint("arduino-mega", True, flash + [footprint.Item("bvq_st", "controller state", 812, "RAM")],
                             flash_total=9000, ram_total=1700)
    assert not ok.problems() and "controller: 972 of 1,024 B, 5.1 % spare (ok)" in footprint.report(ok)
    # static RAM counts against the MCU's RAM less the stack reserve: 7,680 B on the Mega
    full = footprint.Footprint("arduino-mega", True, [], flash_total=9000, ram_total=7400)
    assert full.problems() == ["arduino-mega: static RAM (of 8192 B, 512 B kept for the stack) 7400 of 7680 B "
                               "leaves 3.6 % spare, under the 5 % headroom"]


def test_footprint_time_budgets_from_a_sketch_run():
    """--timing's budgets: the longest whole tick, tick of its own and timed decision of the run, at
    the board's clock; a decision over its budget or under 5 % spare fails, naming the budget."""
    from types import SimpleNamespace as T
    ticks = [T(tick_cycles=2300, tick_isr_cycles=100, decide_cycles=290),
             T(tick_cycles=2100, tick_isr_cycles=0, decide_cycles=310)]
    frozen = footprint.timing_budgets(ticks, 16.0, online=False)
    assert [(b.used, b.limit) for b in frozen] == [(2300, 4800), (2200, 1600), (310, 320)]
    fp = footprint.Footprint("arduino-mega", True, [], timing=frozen)
    assert fp.problems() == [
        "arduino-mega: the tick's own CPU time (<= 100 us) 2200 of 1600 cycles is over the budget",
        "arduino-mega: bvq_decide (<= 20 us) 310 of 320 cycles leaves 3.1 % spare, under the 5 % headroom"]
    online = footprint.timing_budgets(ticks, 16.0, online=True)
    assert online[2].limit == 960 and "update" in online[2].name and online[2].spare > footprint.HEADROOM


def test_footprint_without_compiler_says_not_measured(monkeypatch):
    monkeypatch.setattr(footprint.tools, "missing", lambda *t: list(t))
    for b in BUILT:
        fp = footprint.measure(random_policy(), b.name)
        assert not fp.measured and "NOT MEASURED" in footprint.report(fp)


def test_cli_export_and_refusal(tmp_path):
    pol = tmp_path / "p.json"
    save(random_policy(seed=2), pol)
    r = CliRunner().invoke(main, ["export", "--target", "c-header", "--policy", str(pol), "-o", str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    assert "agreement" in r.output and (tmp_path / "o" / "bvq_policy.h").is_file()
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "keep").write_text("")
    r = CliRunner().invoke(main, ["export", "--target", "arduino-mega", "--policy", str(pol), "-o", str(tmp_path / "x")])
    assert r.exit_code == 2 and "--force" in r.output
    r = CliRunner().invoke(main, ["export", "--target", "arduino-mega", "--policy", str(pol), "-o", str(tmp_path / "y"),
                                  "--name", "my-robot"])
    assert r.exit_code == 2 and "C identifier" in r.output
    r = CliRunner().invoke(main, ["export", "--target", "arduino-mega", "--policy", str(pol), "-o", str(tmp_path / "y"),
                                  "--pwm-left", "22"])
    assert r.exit_code == 2 and "not a PWM pin" in r.output


@pytest.mark.toolchain
def test_cli_verify_footprint(tmp_path):
    require("arduino-builder", "avr-gcc")
    pol = tmp_path / "p.json"
    save(random_policy(seed=2), pol)
    r = CliRunner().invoke(main, ["verify-footprint", "--policy", str(pol), "--target", "arduino-mega"])
    assert r.exit_code == 0, r.output
    assert "Q-table" in r.output and "measured from" in r.output
