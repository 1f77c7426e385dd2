"""Issue 22 item 4, end to end without hardware: `bvq emulate` plays two Sharp units (each ADC
input follows its unit's curve for the distance in a target file, the stand-in for the flat
target), `bvq calibrate` walks through the distances against it, and the profile it writes reads
each unit's distances to within 6 % over 10-80 cm (the typical LUT is off by up to a third);
the exported firmware for that profile then decides in simavr as the reference does with its
two LUTs."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from helpers import start_emulator
from toolchain import require, require_file

from bvq.boards import get_board
from bvq.pipeline import policy as pf
from bvq.pipeline import reference as ref
from bvq.pipeline.defaults import DEFAULT_POLICY
from bvq.pipeline.quantize import quantize
from bvq.pipeline.sharp import Curve
from bvq.robot import load
from bvq.robot.curve import unit_pipeline
from bvq.verify import bitexact, runchecks
from bvq.verify.expected import Shortcut
from bvq.verify.runners import runner_for
from bvq.verify.vectors import mixed_vectors

UNITS = (Curve(31.0, 1.2, 0.02), Curve(22.0, 3.0, 0.15))  # a high unit and a low, flat one
#: the stated bound (docs/robot.md): every distance 10-80 cm read within this fraction
BOUND = 0.06


def unit_toml(path):
    path.write_text("".join(f"[sensors.{s}.curve]\na = {u.a}\nb = {u.b}\nc = {u.c}\n\n"
                            for s, u in zip(("left", "right"), UNITS)))
    return path


def calibrate(port, target_file, out):
    """`bvq calibrate` as a user runs it: at each prompt the target moves (the file), then Enter."""
    p = subprocess.Popen([sys.executable, "-m", "bvq", "calibrate", "--port", port, "-o", str(out)], text=True,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, bufsize=1)
    text = []
    for line in p.stdout:
        text.append(line)
        if m := re.search(r"put the flat target ([\d.]+) cm", line):
            target_file.write_text(m.group(1) + "\n")
            time.sleep(0.3)  # the emulator's player and the harness poll every 20 and 10 ms
            p.stdin.write("\n")
            p.stdin.flush()
    assert p.wait(120) == 0, "".join(text) + p.stderr.read()
    return "".join(text)


def read_back_error(pipe, right: bool, unit: Curve) -> float:
    """The largest error, as a fraction of the distance, of what ``pipe`` reads for ``unit`` over
    10-80 cm (the ADC's code as simavr converts the millivolts the emulator feeds)."""
    worst = 0.0
    for cm in np.arange(10.0, 80.01, 0.5):
        code = round(unit.voltage(cm) * 1000) * 1024 // 5000
        worst = max(worst, abs(ref.adc_to_mm(pipe, code, right) / 10.0 - cm) / cm)
    return worst


@pytest.mark.toolchain
def test_calibrate_an_emulated_unit_then_decide_with_its_luts_in_simavr(tmp_path):
    board = get_board("arduino-mega")
    require(*board.build.tools, "gcc")
    require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")
    target_file = tmp_path / "target_cm.txt"
    proc, port = start_emulator(["--target", board.name, "--unit", str(unit_toml(tmp_path / "unit.toml")),
                                 "--target-file", str(target_file)], wait_s=180)
    try:
        out = calibrate(port, target_file, tmp_path / "cal.toml")
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=30)
    assert out.count("put the flat target") == 8 and out.count(" mV ") == 16
    robot = load(tmp_path / "cal.toml")
    policy = pf.load(DEFAULT_POLICY)
    typical = policy.pipeline(board.target)
    cal = unit_pipeline(typical, robot)
    for k, unit in enumerate(UNITS):
        assert read_back_error(cal, k == 1, unit) <= BOUND, (k, robot.sensors)
    assert max(read_back_error(typical, k == 1, u) for k, u in enumerate(UNITS)) > 0.25  # what it was worth
    # the calibrated profile's firmware core in simavr decides as the reference with its two LUTs
    sc = Shortcut(cal, quantize(policy.q).q8)
    runner = runner_for(board)
    prog = runner.program(board, bitexact.render_core(policy, board.name, tmp_path, robot), tmp_path)
    v = mixed_vectors(sc.p, sc, 5_000, 0, cross=False)
    row = runchecks.check_decisions(sc, v, runner, board, prog, tmp_path, "calibrated")
    assert row.vectors == len(v) and row.mismatches == 0, row.note


@pytest.mark.toolchain
def test_a_floor_learning_board_reports_its_raw_codes_in_sensors_frames(tmp_path):
    """TELEMETRY carries the floor-corrected codes; SENSORS the ADC's own: at 600 mV (code 122, the
    floor's start) the floor takes 122 - 61 = 61 off, and the link adds it back."""
    require("avr-gcc", "arduino-builder", "gcc")
    require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")
    from bvq.codegen.export import ExportOptions, export
    from bvq.codegen.online import OnlineOptions
    from bvq.telemetry.codec import StreamDecoder
    from bvq.telemetry.link import Link
    from bvq.telemetry.sensors import read_codes
    from bvq.verify.firmware import build
    from bvq.verify.runners.simavr import SimavrBoard
    from bvq.verify.tools import build_simavr_pty

    board = get_board("arduino-mega")
    export(pf.load(DEFAULT_POLICY), board.name, tmp_path / "fw", ExportOptions(online=OnlineOptions()))
    elf = build(board, tmp_path / "fw", "bvq_robot", tmp_path / "build")
    raw = board.target.adc_code(0.6)
    with SimavrBoard(build_simavr_pty(tmp_path / "pty"), board.emulator.mcu, elf, tmp_path / "marks.txt",
                     mv=(600, 600), realtime=True) as b:
        link = Link(b.port, 115200)
        try:
            codes = read_codes(link, 25)
            dec, tlm, end = StreamDecoder(), [], time.monotonic() + 10
            while len(tlm) < 10 and time.monotonic() < end:  # telemetry again once the request stopped
                tlm += [p.values for p in dec.feed(link.read()) if p.name == "telemetry"]
        finally:
            link.close()
    assert codes == [(raw, raw)] * 25 and raw == 122
    assert len(tlm) == 10 and {(v["adc_l"], v["adc_r"]) for v in tlm} == {(61, 61)}
