"""Online learning on the board: the tick twin is the simulator's learning loop; the online core
is bit-exact with it on host gcc, in simavr and in QEMU (a planted bug is caught); the Mega sketch
meets its budgets in simavr; every board's export builds; a power cut at any EEPROM write leaves
the previous table or the flash table, never a torn one."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner
from toolchain import require, require_file

from bvq.boards import get_board, target_of
from bvq.cli import main
from bvq.codegen import render
from bvq.codegen.export import ExportOptions, render_files
from bvq.codegen.online import OnlineOptions, online_summary, trim_for
from bvq.errors import BvqError
from bvq.learn import online
from bvq.pipeline import policy as pf
from bvq.pipeline import tick as tk
from bvq.pipeline.defaults import resolve_policy
from bvq.pipeline.quantize import quantize
from bvq.pipeline.trim import TrimParams
from bvq.robot import DEFAULT, load, trained_for
from bvq.robot.profile import odo_params
from bvq.sim.config import load_config
from bvq.sim.world import World
from bvq.verify import bitexact, footprint, powerloss, runchecks, sketch
from bvq.verify.runners import host_runner

POLICY = pf.load(resolve_policy(None))
MEGA = get_board("arduino-mega")


def test_the_boards_tick_learns_as_the_simulators_loop():
    """Episodes of bvq.learn.online fed, tick by tick, through pipeline/tick.py's board: the same
    table, generator, update count, wheel trim (its t, sums and window) and Sharp floors (f and c,
    as the firmware's export has them on) after each (the last
    sensing, after the last step, reaches the board when it is its arrival, as bvq hil
    --online-learning sends it)."""

    pipe = POLICY.pipeline(target_of(DEFAULT.board.name))
    world = World(load_config("static"), pipeline=pipe, robot=DEFAULT)
    lp, on = online.start(POLICY, {"floor": True}, False, DEFAULT)
    learning = on.learning
    assert on.tp is not None and on.fp is not None  # the default robot has encoders: the trim learns
    q8 = quantize(POLICY.q).q8
    board = tk.BoardState.start(odo_params(DEFAULT, pipe.target.pwm_max), (0, 0),
                                tk.Online.start(lp, q8, on.tp, on.fp))
    terminal, trims, floors = 0, set(), set()
    for ep in range(5):
        seen, sense = [], world.sense
        world.sense = lambda: seen.append(sense()) or seen[-1]  # reset's first reading too
        online.episode(world, pipe, on, seed=100 + ep, layout=200 + ep)
        world.sense = sense
        board.odo.set_goal(world.board.odo.gx >> 8, world.board.odo.gy >> 8)
        board.reset(0, 0)
        for s in seen if world.reached else seen[:-1]:
            tk.tick(pipe, q8, board, s.adc_left, s.adc_right, s.enc_left, s.enc_right, s.flags)
        terminal += world.reached
        b = board.online.learning
        assert (b.q, b.rng, b.updates) == (learning.q, learning.rng, learning.updates), f"episode {ep}"
        assert vars(board.online.trim) == vars(on.trim), f"episode {ep}"
        assert vars(board.online.floor) == vars(on.floor), f"episode {ep}"
        trims.add(on.trim.t)
        floors.add(tuple(on.floor.f))
    assert terminal >= 3 and learning.updates > 200 and len(trims - {0}) >= 2
    assert (on.fp.start, on.fp.start) not in floors  # the floors moved off their start


def test_an_online_export_ships_the_learner_and_its_store():
    files, _ = render_files(POLICY, "arduino-mega", ExportOptions(online=OnlineOptions(save_every=40)))
    names = {Path(k).name for k in files}
    assert {"bvq_learn.c", "bvq_learn.h", "bvq_persist.c", "bvq_persist.h", "bvq_nv.c"} <= names
    h = next(v for k, v in files.items() if k.endswith("bvq_persist.h"))
    assert "#define BVQ_NV_SAVE_EVERY 40u" in h and "#define BVQ_NV_SLOT 334u" in h
    assert "#define BVQ_ONLINE 1" in next(v for k, v in files.items() if k.endswith("bvq_policy.h"))
    frozen, _ = render_files(POLICY, "arduino-mega", ExportOptions())
    assert not any("learn" in k or "persist" in k for k in frozen)
    text = [v for k, v in files.items() if k.endswith((".c", ".h")) and "telemetry" not in k]
    assert max(len(ln) for t in text for ln in t.splitlines()) <= 80


@pytest.mark.parametrize("args, message", [
    (["--zeros"], "--zeros, --save-every, --no-trim, --frozen-table and --no-floor are for --online-learning"),
    (["--no-trim"], "are for --online-learning"),
    (["--frozen-table"], "are for --online-learning"),
    (["--no-floor"], "are for --online-learning"),
    (["--online-learning", "--save-every", "0"], "--save-every must be 1..65535"),
    (["--online-learning", "--frozen-table", "--no-trim", "--no-floor"], "the board would learn nothing"),
])
def test_export_options_bad_input_is_one_line(tmp_path, args, message):
    r = CliRunner().invoke(main, ["export", "--target", "arduino-mega", "-o", str(tmp_path / "fw"), *args])
    assert r.exit_code == 2 and message in r.output and not (tmp_path / "fw").exists(), r.output
    assert len(r.output.strip().splitlines()) == 1


def test_the_trim_is_on_by_default_and_the_options_turn_it_off_or_freeze_the_table(tmp_path):
    def policy_h(**kw):
        files, _ = render_files(POLICY, "arduino-mega", ExportOptions(online=OnlineOptions(**kw)))
        return "".join(v for k, v in files.items() if k.endswith(("bvq_policy.h", "bvq_learn.h")))

    on, off, frozen = policy_h(), policy_h(trim=False), policy_h(table=False)
    assert "#define BVQ_TRIM 1" in on and "#define BVQ_TRIM_LIMIT 256" in on and "#define BVQ_LEARN_TABLE 1u" in on
    assert "BVQ_TRIM" not in off and "#define BVQ_LEARN_TABLE 0u" in frozen and "#define BVQ_TRIM 1" in frozen
    r = CliRunner().invoke(main, ["export", "--target", "arduino-mega", "--online-learning", "--frozen-table",
                                  "-o", str(tmp_path / "fw")])
    assert r.exit_code == 0 and "frozen (--frozen-table); a wheel trim from the encoders" in r.output, r.output
    robot = trained_for(POLICY)
    blind = replace(robot, encoders=replace(robot.encoders, kind="none"))
    line = online_summary(POLICY, OnlineOptions(), blind, MEGA.target.pwm_max)
    assert f"; no wheel trim (robot {blind.name} has no encoders); " in line, line
    assert "#define BVQ_TRIM" not in "".join(render_files(POLICY, "arduino-mega", ExportOptions(
        robot=blind, online=OnlineOptions()))[0].values())


def test_the_floor_is_on_by_default_and_no_floor_leaves_it_out(tmp_path):
    def policy_h(**kw):
        files, _ = render_files(POLICY, "arduino-mega", ExportOptions(online=OnlineOptions(**kw)))
        return next(v for k, v in files.items() if k.endswith("bvq_policy.h"))

    on, off = policy_h(), policy_h(floor=False)
    fp = tk.floor_params(MEGA.target)
    assert (fp.nominal, fp.start, fp.low, fp.unit_shift) == (61, 122, 8, 0)
    for name, v in (("NOMINAL", 61), ("START", 122), ("LOW", 8), ("UNIT_SHIFT", 0)):
        assert f"#define BVQ_FLOOR_{name} {v}" in on
    assert "#define BVQ_FLOOR 1" in on and "bvq_floor_t floor;" in on and "BVQ_FLOOR" not in off
    assert "#define BVQ_FLOOR_UNIT_SHIFT 2" in next(v for k, v in render_files(POLICY, "stm32f103", ExportOptions(
        online=OnlineOptions()))[0].items() if k.endswith("bvq_policy.h"))
    r = CliRunner().invoke(main, ["export", "--target", "arduino-mega", "--online-learning", "--frozen-table",
                                  "--no-trim", "-o", str(tmp_path / "fw")])
    assert r.exit_code == 0 and "frozen (--frozen-table); no wheel trim (--no-trim); each Sharp's floor" in r.output
    line = online_summary(POLICY, OnlineOptions(floor=False), DEFAULT, MEGA.target.pwm_max)
    assert line.endswith("; no Sharp floor (--no-floor)"), line
    robot = trained_for(POLICY)
    blind = replace(robot, encoders=replace(robot.encoders, kind="none"))
    with pytest.raises(BvqError, match="the board would learn nothing"):  # no encoders, no trim, no floor
        render_files(POLICY, "arduino-mega", ExportOptions(robot=blind, online=OnlineOptions(table=False, floor=False)))
    assert "#define BVQ_FLOOR 1" in "".join(render_files(POLICY, "arduino-mega", ExportOptions(
        robot=blind, online=OnlineOptions(table=False)))[0].values())  # there only the floor learns


@pytest.mark.toolchain
def test_the_online_tick_is_bit_exact_everywhere_and_a_planted_bug_is_caught(tmp_path, monkeypatch):
    require("gcc", "avr-gcc", "qemu-system-arm", "arm-none-eabi-gcc")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    rows = bitexact.verify_online_ticks(POLICY, bitexact.Sizes(ticks_host=20_000, ticks_emulated=1_500), tmp_path)
    assert len(rows) == 8 and all(r.status == "ok" and r.mismatches == 0 for r in rows), rows
    assert all("arrivals (terminal)" in r.note and "whole tables (0 differ)" in r.note for r in rows)
    trims = [r for r in rows if "only the Sharp floor" not in r.check]
    assert all("wheel trim every tick" in r.note and " 0 steps up" not in r.note for r in trims)
    assert any("frozen table" in r.check and "learner: 0 updates" in r.note for r in rows)
    assert all("Sharp floor every tick" in r.note and " 0 falls" not in r.note for r in rows)
    host = [r for r in rows if r.check.startswith("host gcc") and r.vectors >= 20_000]
    assert host and all(" 0 rises" not in r.note and " 0 window counts" not in r.note for r in host), host
    real = render.render

    def planted(name, ctx):  # the terminal update forgets that the episode ended
        return real(name, ctx).replace("(void)bvq_learn_finish(&s->learn, t->d.state, 1);",
                                       "(void)bvq_learn_finish(&s->learn, t->d.state, 0);")

    monkeypatch.setattr(render, "render", planted)
    assert _planted_row(tmp_path / "bug").mismatches > 0

    def wrong_way(name, ctx):  # the trim steps away from equal speeds
        return real(name, ctx).replace("    t += BVQ_TRIM_STEP;", "    t -= BVQ_TRIM_STEP;")

    monkeypatch.setattr(render, "render", wrong_way)
    assert _planted_row(tmp_path / "trim-bug").mismatches > 0

    def every_tick(name, ctx):  # the floor's window counts every tick, not only on decision ticks
        return real(name, ctx).replace("} else if (s->learn.due == 1u\n               && ++s->floor.c[side] == 0) {",
                                       "} else if (++s->floor.c[side] == 0) {")

    monkeypatch.setattr(render, "render", every_tick)
    assert _planted_row(tmp_path / "floor-bug").mismatches > 0

    def guard_on_codes(name, ctx):  # the rail guard reads the left sensor's corrected code, not its raw one
        return real(name, ctx).replace("if (t->fault || rail_r) {", "if (bvq_at_rail(t->adc_left) || rail_r) {")

    monkeypatch.setattr(render, "render", guard_on_codes)
    assert _planted_row(tmp_path / "guard-bug").mismatches > 0

    def one_step_short(name, ctx):  # the compact LUT subtracts one step fewer than the knot needs
        return real(name, ctx).replace("u; j; j--) {", "u; j > 1u; j--) {")

    monkeypatch.setattr(render, "render", one_step_short)
    assert _planted_row(tmp_path / "lut-bug").mismatches > 0


def _planted_row(work: Path):
    ctx = bitexact.seq_context(POLICY, quantize(POLICY.q).q8, bitexact.trained_for(POLICY), MEGA.target,
                               OnlineOptions())
    core = bitexact.render_core(POLICY, MEGA.name, work, online=OnlineOptions())
    row = runchecks.check_sequences(ctx, host_runner(), None, host_runner().program(None, core, work), work, 20_000, 0)
    assert row.status == "FAIL", row
    return row


@pytest.mark.toolchain
def test_the_online_sketch_decides_as_its_twin_within_budget(tmp_path):
    require("avr-gcc", "arduino-builder", "gcc")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    ticks, _ = sketch.run_sketch(POLICY, tmp_path, online=OnlineOptions())
    assert ticks and all(t.ok for t in ticks)
    mhz = MEGA.target.f_cpu_hz / 1e6
    whole, decision = max(t.tick_cycles for t in ticks), max(t.decide_cycles for t in ticks)
    half = max(t.learn_cycles for t in ticks)
    print(f"\nonline Mega sketch: tick <= {whole} cycles ({whole / mhz:.0f} us); decide + update + choice "
          f"<= {decision} ({decision / mhz:.1f} us); the learner's half in the ADC wait <= {half} ({half / mhz:.1f} us)")
    assert whole <= 300 * mhz and decision <= 60 * mhz
    assert half < 104 * mhz  # it fits the second conversion (13 ADC clocks at 125 kHz)


@pytest.mark.toolchain
def test_every_online_firmware_builds_within_the_budget(tmp_path):
    require("avr-gcc", "arduino-builder", "arm-none-eabi-gcc", "make")
    for b in ("arduino-mega", "arduino-uno", "stm32f103"):
        fp = footprint.measure(POLICY, b, tmp_path / b, ExportOptions(
            robot=replace(bitexact_robot(), board=replace(bitexact_robot().board, name=b, pins={})),
            online=OnlineOptions()))
        assert fp.measured and not fp.problems(), (b, fp.problems())
        # the tables (the LUT compact: anchors and byte steps) + the 320 B table + state, with
        # the 5 % headroom problems() holds
        assert 850 <= fp.controller <= 1024 * (1 - footprint.HEADROOM), (b, fp.controller)
        assert {"bvq_lut", "bvq_lut_d"} <= {i.symbol for i in fp.items}, (b, fp.items)


def bitexact_robot():
    return trained_for(POLICY)


@pytest.mark.toolchain
def test_a_calibrated_robots_online_tick_is_bit_exact_and_fits_every_board(tmp_path):
    """Two units' LUTs, compact, on a learning board (issue 23 item 3): the tick bit-exact on
    host gcc, in simavr and QEMU, and every board's build with its 5 % headroom (before the
    compact LUTs: 990 B on the Mega, 1,043 B on the Blue Pill, over the budget)."""
    require("gcc", "avr-gcc", "arduino-builder", "arm-none-eabi-gcc", "make", "qemu-system-arm")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    path = tmp_path / "cal.toml"
    path.write_text("[sensors.left.curve]\na = 31.0\nb = 1.2\nc = 0.02\n\n[sensors.right.curve]\na = 22.0\nb = 3.0\nc = 0.15\n")
    cal, opts = load(path), OnlineOptions(floor=False)
    rows = bitexact.verify_online_ticks(POLICY, bitexact.Sizes(ticks_host=5_000, ticks_emulated=500), tmp_path / "t", cal, opts)
    assert len(rows) == 7 and all(r.status == "ok" and r.mismatches == 0 for r in rows), rows
    for b in ("arduino-mega", "stm32f103"):
        fp = footprint.measure(POLICY, b, tmp_path / b, ExportOptions(
            robot=replace(cal, board=replace(cal.board, name=b, pins={})), online=opts))
        assert {"bvq_lut_d", "bvq_lut_r_d"} <= {i.symbol for i in fp.items}, (b, fp.items)
        assert fp.measured and not fp.problems(), (b, fp.controller, fp.problems())


@pytest.mark.toolchain
def test_a_power_cut_at_any_eeprom_write_leaves_the_previous_table_or_the_flash_table(tmp_path, monkeypatch):
    require("avr-gcc", "arduino-builder", "gcc")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")
    c = powerloss.run_cuts(POLICY, MEGA, tmp_path / "ok")
    print("\n" + powerloss.summary(c))
    assert not c.bad, c.bad[:5]
    assert c.commits >= 3 and len(c.boots) == 2 * len(c.writes) + 1
    assert {b[2] for b in c.boots} == {powerloss.BOOT_FLASH, powerloss.BOOT_RESTORED}
    real = render.render

    def planted(name, ctx):  # every save carries the same sequence number
        return real(name, ctx).replace("    bvq_nv.seq++;\n", "")

    monkeypatch.setattr(render, "render", planted)
    bad = powerloss.run_cuts(POLICY, MEGA, tmp_path / "bug")
    assert any("not the last save" in b for b in bad.bad), bad.bad[:3]


@pytest.mark.parametrize("field, value", [("leak", 5), ("limit", 1024), ("step", 0), ("count_shift", 16)])
def test_trim_constants_the_c_cannot_hold_are_refused_in_one_line(field, value):
    tp = replace(TrimParams(0, 0), **{field: value})
    with pytest.raises(BvqError, match=f"wheel trim: {field} must be"):
        trim_for(POLICY, OnlineOptions(trim_params=tp), trained_for(POLICY), 255)


@pytest.mark.parametrize("args, message", [
    (["--no-trim"], "--no-trim, --frozen-table and --no-floor are for --online-learning"),
    (["--no-floor"], "are for --online-learning"),
    (["--online-learning", "--no-trim", "--frozen-table", "--no-floor"], "the board would learn nothing"),
])
def test_verify_footprint_takes_the_exports_learning_options(args, message):
    r = CliRunner().invoke(main, ["verify-footprint", "--target", "arduino-mega", *args])
    assert r.exit_code == 2 and message in r.output and len(r.output.strip().splitlines()) == 1, r.output
