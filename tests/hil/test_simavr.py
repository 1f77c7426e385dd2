"""The generated sketch of every Arduino AVR board (Mega, Uno, Nano) in simavr with UART0 on a
real pty (simavr's uart_pty): `bvq monitor` reads its telemetry, the 50 Hz loop's jitter is
measured with telemetry on, a HIL episode matches the pure-Python run tick for tick, and the
motors stop when the HIL host goes quiet."""

from __future__ import annotations

import time
from collections import Counter

import pytest
from click.testing import CliRunner
from toolchain import hil_policy, require, require_file

from bvq.cli import main
from bvq.codegen.export import ExportOptions, export
from bvq.pipeline import policy as pf
from bvq.pipeline import reference
from bvq.verify.sketch import sketch_boards

pytestmark = pytest.mark.toolchain


@pytest.fixture(scope="module", params=sketch_boards(), ids=lambda b: b.name)
def board(request, tmp_path_factory):
    require("avr-gcc", "arduino-builder", "gcc")
    require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")
    from bvq.verify.firmware import build
    from bvq.verify.tools import build_simavr_pty

    b = request.param
    d = tmp_path_factory.mktemp(f"hil-{b.name}")
    pol = hil_policy()
    pf.save(pol, d / "policy.json")
    export(pol, b.name, d / "fw")
    elf = build(b, d / "fw", "bvq_robot", d / "build")
    return {"dir": d, "policy": pol, "elf": elf, "harness": build_simavr_pty(d / "simavr_pty"), "board": b,
            "mcu": b.emulator.mcu}


def test_monitor_reads_500_frames_from_simavr(board, tmp_path):
    from bvq.verify.runners.simavr import SimavrBoard, read_log, tick_jitter
    from bvq.telemetry.csvlog import read_log as read_csv

    log = tmp_path / "marks.txt"
    with SimavrBoard(board["harness"], board["mcu"], board["elf"], log, mv=(900, 1400)) as b:
        r = CliRunner().invoke(main, ["monitor", "--port", b.port, "--frames", "500", "--duration", "60",
                                      "--csv", str(tmp_path / "t.csv"), "--no-live"])
    assert r.exit_code == 0, r.output
    line = next(ln for ln in r.output.splitlines() if "frames (" in ln)
    assert "(500 telemetry)" in line and " 0 CRC errors" in line and " 0 dropped" in line, line
    rows = read_csv(tmp_path / "t.csv")
    pipe = board["policy"].pipeline(board["board"].target)
    q8 = __import__("bvq.pipeline.quantize", fromlist=["quantize"]).quantize(board["policy"].q).q8
    for i in range(len(rows["seq"])):  # the board's decisions are the reference's
        d = reference.decide(pipe, q8, int(rows["adc_l"][i]), int(rows["adc_r"][i]), int(rows["bearing"][i]),
                             int(rows["flags"][i]) & 1)
        assert (d.mm_left, d.mm_right, d.state, d.action, d.duty_left, d.duty_right) == (
            rows["mm_l"][i], rows["mm_r"][i], rows["state"][i], rows["action"][i], rows["pwm_l"][i], rows["pwm_r"][i])
    marks = read_log(log)[0]
    spans = [c3 - c2 for (v2, c2), (v3, c3) in zip(marks, marks[1:]) if (v2, v3) == (2, 3)]
    board_cycles, seq = [int(c) for c in rows["decide_cycles"]], [int(k) for k in rows["seq"]]
    # telemetry's decide_cycles (the board's timer at clk/1) is simavr's exact count plus the
    # fixed 6 cycles of the two timer reads and the marks on every frame: the sketch times the
    # decision with interrupts held off, so neither window can catch timer 0's millis interrupt
    # or the ADC's (about 96 and 55 cycles) without the other
    extra = Counter(c - spans[k] for k, c in zip(seq, board_cycles))
    assert extra == Counter({6: len(seq)}), extra
    j = tick_jitter(marks)
    print(f"\n50 Hz loop with telemetry on, simavr: {j}")
    assert j["ticks"] >= 500
    assert abs(j["mean_period_us"] - 20000) < 1
    assert max(-j["min_dev_us"], j["max_dev_us"]) < 50  # measured about 9 us


def test_hil_episode_matches_python_tick_for_tick(board):
    from bvq.verify.runners.simavr import SimavrBoard

    with SimavrBoard(board["harness"], board["mcu"], board["elf"], board["dir"] / "hil_marks.txt") as b:
        r = CliRunner().invoke(main, ["hil", "--port", b.port, "--policy", str(board["dir"] / "policy.json"),
                                      "--target", board["board"].name,
                                      "--scenario", "static", "--seed", "3", "--max-steps", "300"])
    assert r.exit_code == 0, r.output
    print("\n" + r.output)
    assert "identical to the pure-Python run: 300/300 ticks" in r.output


def test_motors_stop_within_100ms_when_host_goes_quiet(board, tmp_path):
    from bvq.hil.controller import HilController
    from bvq.verify.runners.simavr import F_CPU, SimavrBoard, read_log
    from bvq.sim.world import Sensing
    from bvq.telemetry.link import Link

    b_ = board["board"]
    pins = b_.default_pins
    dirs = (pins.in1_left, pins.in2_left, pins.in1_right, pins.in2_right)
    ports = sorted({b_.port_bit(p)[0] for p in dirs})
    masks = {port: sum(1 << b_.port_bit(p)[1] for p in dirs if b_.port_bit(p)[0] == port) for port in ports}
    log = tmp_path / "m.txt"
    with SimavrBoard(board["harness"], board["mcu"], board["elf"], log, realtime=True, watch=tuple(ports)) as b:
        link = Link(b.port, 115200)
        hil = HilController(link, 255)
        hil.reset(None)
        s = Sensing(300, 300, 0, 0, 0, 0, 0.0, 0.0, False)
        for _ in range(20):
            hil.act(None, s)
        time.sleep(0.6)  # the host goes quiet (simavr paced to the wall clock)
        link.close()
    marks, writes = read_log(log)
    last_decide = [c for v, c in marks if v == 3][-1]
    # the direction pins as one value over their ports, at every change
    state, seen = {p: 0 for p in ports}, []
    for a, v, c in writes:
        if a in masks:
            state[a] = v & masks[a]
            seen.append((c, any(state.values())))
    driven = [on for c, on in seen if c <= last_decide]
    assert driven and driven[-1]  # the wheels were turning at the last decision
    off = [c for c, on in seen if c > last_decide and not on]
    assert off, "motors never stopped"
    ms = (off[0] - last_decide) * 1000 / F_CPU
    print(f"\nmotors off {ms:.1f} ms after the last HIL decision")
    assert 80 <= ms <= 100


def test_sketch_without_telemetry_still_builds(board, tmp_path):
    from bvq.verify.firmware import build

    export(board["policy"], board["board"].name, tmp_path / "fw", ExportOptions(telemetry=None))
    files = {p.name for p in (tmp_path / "fw" / "bvq_robot").iterdir()}
    assert "bvq_link.c" not in files and "bvq_telemetry.h" not in files
    assert "Serial" not in (tmp_path / "fw" / "bvq_robot" / "bvq_robot.ino").read_text()
    assert build(board["board"], tmp_path / "fw", "bvq_robot", tmp_path / "build").is_file()
