"""The ATtiny85: its fixed pins and facts, open-loop odometry for any robot, the refusals of what
does not fit (one line, nothing written), the Makefile build within its flash and RAM, the core
bit-exact in simavr's attiny85 core, and the built firmware in simavr with its bit-banged
telemetry decoded from the TX pin: every frame the tick twin's, the stack's high-water mark
measured, decide_cycles the exact cycles."""

from __future__ import annotations

from dataclasses import replace

import pytest
from helpers import one_line_error, random_policy
from toolchain import require, require_file

from bvq.boards import attiny85, get_board
from bvq.cli import main
from bvq.codegen.export import ExportOptions, export, policy_sha, render_files
from bvq.codegen.telemetry import TelemetryOptions
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline import tick as tk
from bvq.pipeline.actions import Reflex
from bvq.pipeline.defaults import DEFAULT_POLICY
from bvq.pipeline.quantize import quantize
from bvq.robot import DEFAULT, on_board, robot_for, validate
from bvq.telemetry.codec import StreamDecoder
from bvq.verify import bitexact, firmware, footprint, runchecks, tools
from bvq.verify.expected import Shortcut
from bvq.verify.runners import runner_for
from bvq.verify.runners.simavr import read_log
from bvq.verify.runners.simavr_softuart import SoftUartBoard, stack_bytes, summary
from bvq.verify.vectors import mixed_vectors

TINY = get_board("attiny85")
OPEN = replace(DEFAULT, encoders=replace(DEFAULT.encoders, kind="none"))


def _need_avr():
    require(*TINY.build.tools, "gcc")
    require_file("/usr/include/simavr/sim_avr.h", "libsimavr-dev")


def test_the_pins_are_its_five_usable_ones_and_nothing_hears_the_host():
    bits = sorted(b for b, _ in TINY.pin_plan.values())
    assert bits == [0, 1, 2, 3, 4]  # PB5 stays RESET: ISP programming
    assert TINY.encoder_kinds == ("none",) and not TINY.hears_host and TINY.nv is None
    assert (TINY.upload.avrdude_part, TINY.upload.programmer, TINY.upload.port) == ("t85", "usbasp", False)
    assert dict(TINY.upload.fuses) == {"lfuse": 0xE1, "hfuse": 0xDC, "efuse": 0xFF} and TINY.upload.isp
    assert TINY.mcu.ram_bytes == 512 and TINY.mcu.flash_bytes == 8192 and TINY.emulator.gpior == (0x31, 0x32, 0x33)
    with pytest.raises(BvqError, match="attiny85: its pins are fixed"):
        render_files(random_policy(), "attiny85", ExportOptions(pins={"pwm_left": 1}, robot=OPEN))


def test_a_robot_with_encoders_runs_open_loop_on_it():
    """No pin is left for encoders: the shipped robot (quadrature) dead-reckons from its duties on
    the ATtiny85, in the firmware and in the robot every command simulates; other boards keep them."""
    pol = pf.load(DEFAULT_POLICY)
    assert robot_for(pol, None, "policy", "attiny85").encoders.kind == "none"
    assert robot_for(pol, None, "policy", "arduino-uno").encoders.kind == "quadrature"
    assert on_board(DEFAULT, "stm32f103") is DEFAULT
    tiny = render_files(pol, "attiny85")[0]["src/bvq_policy.h"]
    uno = render_files(pol, "arduino-uno")[0]["bvq_robot/bvq_policy.h"]
    assert "#define BVQ_ODO_OPEN_LOOP 1" in tiny and "#define BVQ_ODO_OPEN_LOOP 0" in uno
    # a profile of its own that names encoders on the ATtiny85 is refused, naming the kind
    mine = replace(DEFAULT, board=replace(DEFAULT.board, name="attiny85", pins={}))
    with pytest.raises(BvqError, match="attiny85: quadrature encoders are not supported"):
        validate(mine)


def test_what_does_not_fit_is_refused_before_anything_is_written(runner, tmp_path, monkeypatch):
    out = tmp_path / "out"
    r = runner.invoke(main, ["export", "--target", "attiny85", "--online-learning", "-o", str(out)])
    line = one_line_error(r)
    assert "online learning does not fit" in line and "320 B of RAM" in line and "512 B" in line, line
    assert not out.exists() and list(tmp_path.iterdir()) == []
    # an action set that reverses cannot be driven: refused, naming the forward ones
    back = tmp_path / "back.json"
    pf.save(random_policy("paper", "spin-reverse", seed=2), back)
    line = one_line_error(runner.invoke(main, ["export", "--target", "attiny85", "--policy", str(back), "-o", str(out)]))
    assert "drives forward only" in line and "spin-reverse reverses (spin_left -0.5, 0.5)" in line, line
    assert "paper" in line and "gate" in line and not out.exists()
    # the largest table a forward pipeline has (160 states x 6 actions) fits the limit; a lower one refuses it
    big = tmp_path / "big.json"
    pf.save(random_policy("side-contact", "veer-slow", Reflex(3.0, 350), seed=2), big)
    assert 160 * 6 <= attiny85.TABLE_LIMIT
    monkeypatch.setattr(attiny85, "TABLE_LIMIT", 900)
    line = one_line_error(runner.invoke(main, ["export", "--target", "attiny85", "--policy", str(big), "-o", str(out)]))
    assert "960 B of flash, over the 900 B" in line, line
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["back.json", "big.json"]
    with pytest.raises(BvqError, match=r"attiny85: telemetry at 9600 baud: .* sends 20619\.\.1333333 baud"):
        render_files(random_policy(), "attiny85", ExportOptions(telemetry=TelemetryOptions(baud=9600)))
    assert TINY.bit_cycles(115200) == 139 and TINY.bit_cycles(57600) == 278


def test_hil_is_refused_in_one_line(runner):
    line = one_line_error(runner.invoke(main, ["hil", "--port", "/dev/null", "--target", "attiny85"]))
    assert "attiny85: its firmware's link only talks (no receive line)" in line and "bvq monitor" in line


def test_hil_with_several_boards_refuses_the_attiny85_before_any_port_opens(runner, tmp_path):
    """The multi-port path (one robot a board) refuses it as the one-port path does, naming its port;
    the ports do not exist, so a check after the ports open would say that instead."""
    p1, p2 = str(tmp_path / "p1"), str(tmp_path / "p2")
    r = runner.invoke(main, ["hil", "--port", p1, "--port", p2, "--target", "arduino-uno", "--target", "attiny85",
                             "--scenario", "swap"])
    assert r.exit_code == 2
    assert one_line_error(r) == (f"bvq: error: attiny85: its firmware's link only talks (no receive line), so it "
                                 f"cannot take HIL inputs; watch it with `bvq monitor --port {p2}`, or run HIL on "
                                 "another board")


@pytest.mark.toolchain
def test_it_builds_within_its_flash_and_ram(tmp_path):
    """The shipped policy, and the largest forward pipeline (its 960 B table and a reflex)."""
    require(*TINY.build.tools)
    fp = footprint.measure(pf.load(DEFAULT_POLICY), "attiny85", tmp_path / "shipped")
    by = {i.symbol: i for i in fp.items}
    assert fp.measured and by["bvq_q"].where == "flash" and by["bvq_q"].size == 160 and not fp.problems()
    assert fp.ram_total + TINY.mcu.stack_reserve <= TINY.mcu.ram_bytes, fp.ram_total
    print(f"\n{footprint.report(fp)}")
    big = footprint.measure(random_policy("side-contact", "veer-slow", Reflex(3.0, 350), seed=2), "attiny85",
                            tmp_path / "big")
    assert {i.symbol: i.size for i in big.items}["bvq_q"] == 960 and big.flash_total <= 0.95 * TINY.mcu.flash_bytes
    # its tables are over the paper's 1 kB controller budget, as on every board; flash and RAM fit
    assert [x for x in big.problems() if "controller uses" not in x] == [], big.problems()
    print(f"largest table: {big.flash_total} B flash, {big.ram_total} B static RAM")


@pytest.mark.toolchain
def test_the_open_loop_core_is_bit_exact_in_simavrs_attiny85(tmp_path):
    _need_avr()
    pol = random_policy("wide-memory", "gate", Reflex(1.8, 600), seed=3)
    q8, r = quantize(pol.q).q8, runner_for(TINY)
    sc = Shortcut(pol.pipeline(TINY.target), q8)
    core = bitexact.render_core(pol, "attiny85", tmp_path, OPEN)
    prog = r.program(TINY, core, tmp_path)
    row = runchecks.check_decisions(sc, mixed_vectors(sc.p, sc, 3_000, 1, cross=False), r, TINY, prog, tmp_path, "")
    assert row.status == "ok" and row.mismatches == 0 and row.vectors > 3_000, row
    ctx = bitexact.seq_context(pol, q8, OPEN, TINY.target)
    seq = runchecks.check_sequences(ctx, r, TINY, prog, tmp_path, 3_000, 1)
    assert seq.status == "ok" and seq.mismatches == 0 and "open-loop odometry" in seq.note, seq
    print(f"\n{row.note}\n{seq.note}")
    # the forward-only drive is checked: without its clamp the tick sequences differ
    h = (core / "bvq_tick.h").read_text()
    assert h.count("if (t->pwm_left < 0) {") == 1
    (core / "bvq_tick.h").write_text(h.replace("if (t->pwm_left < 0) {", "if (t->pwm_left < -255) {"))
    (tmp_path / "noclamp").mkdir()
    bad = runchecks.check_sequences(ctx, r, TINY, r.program(TINY, core, tmp_path / "noclamp"), tmp_path, 3_000, 1)
    assert bad.status == "FAIL" and bad.mismatches > 0, bad
    (core / "bvq_tick.h").write_text(h)
    # a planted bug (ties to the highest action) is seen on the chip too
    c = (core / "bvq_policy.c").read_text()
    (core / "bvq_policy.c").write_text(c.replace("if (v > top) {", "if (v >= top) {"))
    (tmp_path / "bad").mkdir()
    bad = runchecks.check_decisions(sc, mixed_vectors(sc.p, sc, 3_000, 1, cross=False), r, TINY,
                                    r.program(TINY, core, tmp_path / "bad"), tmp_path, "")
    assert bad.status == "FAIL" and bad.mismatches > 0


def twin_mismatch(pol: pf.Policy, frames: list[dict], clamped: list | None = None) -> str:
    """The first field of the first telemetry frame that is not the tick twin's on the frame's
    own ADC codes (open loop: the twin integrates the duties it drove), or ""; ``clamped``
    collects the frames whose decision asked a wheel to reverse (the forward-only drive's 0)."""
    q8 = quantize(pol.q).q8
    ctx = bitexact.seq_context(pol, q8, OPEN, TINY.target)
    s = tk.BoardState.start(ctx.odo, ctx.goal)
    for k, f in enumerate(frames):
        o = tk.tick(ctx.p, q8, s, f["adc_l"], f["adc_r"], 0, 0, 0)
        d = o.decision
        if clamped is not None and min(d.duty_left, d.duty_right) < 0 and not (o.fault or o.arrived):
            clamped.append(k)
        want = {"mm_l": d.mm_left, "mm_r": d.mm_right, "state": d.state, "action": d.action,
                "pwm_l": o.driven[0], "pwm_r": o.driven[1], "bearing": o.bearing, "x_mm": o.pose[0],
                "y_mm": o.pose[1], "heading": o.pose[2], "mem_l": o.memory[0], "mem_r": o.memory[1],
                "flags": (10 if o.fault else 0) | (40 if o.arrived else 0), "seq": k}
        for key, v in want.items():
            if f[key] != v:
                return f"frame {k}: {key} {f[key]} on the board, {v} in the twin"
    return ""


@pytest.mark.toolchain
def test_the_firmware_in_simavr_talks_through_its_software_uart(tmp_path):
    """4 s of the built firmware, the Sharps swept (some readings at a rail): every byte decoded
    from the TX pin's edges, every frame the twin's, the stack measured by its paint."""
    _need_avr()
    pol = pf.load(DEFAULT_POLICY)
    export(pol, "attiny85", tmp_path / "fw")
    elf = firmware.build(TINY, tmp_path / "fw", "bvq_robot", tmp_path / "obj")
    log, out = tmp_path / "log.txt", tmp_path / "tx.bin"
    with SoftUartBoard(tools.build_simavr_softuart(tmp_path / "h"), TINY, elf, log, seconds=4, mv=None,
                       out=out) as b:
        assert b.wait(120) == 0
    dec = StreamDecoder()
    packets = dec.feed(out.read_bytes())
    frames = [p.values for p in packets if p.name == "telemetry"]
    st, sm = dec.stats, summary(log)
    assert sm["framing_errors"] == 0 and sm["bytes"] == st.bytes > 9_000
    assert st.crc_errors == st.malformed == st.dropped == 0 and len(frames) >= 199, st
    hello = [p.values for p in packets if p.name == "hello"]
    assert hello and hello[0]["n_states"] == 80 and hello[0]["policy"] == int(policy_sha(pol)[:8], 16)
    clamped = []
    assert twin_mismatch(pol, frames, clamped) == "", twin_mismatch(pol, frames)
    assert len(clamped) >= 5 and all(frames[k]["pwm_l"] >= 0 <= frames[k]["pwm_r"] for k in clamped), clamped
    assert sum(f["flags"] & 2 for f in frames) and len({f["state"] for f in frames}) >= 8  # faults, many states
    planted = [dict(f) for f in frames]
    planted[57]["action"] ^= 1
    assert twin_mismatch(pol, planted).startswith("frame 57: action")
    # decide_cycles is the exact count: simavr's marks around bvq_decide plus the timers' reads
    marks, _ = read_log(log)
    starts = {}
    decides = []
    for v, c in marks:
        starts[v] = c
        if v == 3:
            decides.append(c - starts[2])
    assert {f["decide_cycles"] - d for f, d in zip(frames, decides)} == {3}
    # the clock is Timer0's overflow (1.024 ms, millis() steps by 2 now and then): 20 ms a tick, no drift
    t = [f["time_ms"] for f in frames]
    assert {b - a for a, b in zip(t, t[1:])} <= {19, 20, 21} and abs(t[-1] - 20 * (len(t) - 1)) <= 2
    used = stack_bytes(log)
    print(f"\nattiny85: {len(frames)} frames, decide {min(decides)}-{max(decides)} cycles, stack {used} B")
    assert 80 < used <= TINY.mcu.stack_reserve
