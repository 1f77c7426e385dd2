"""``bvq export --no-host-commands``: a frozen robot that only talks. The Mega sketch built with it
runs in simavr with its UART on a pty and ignores a GOAL frame (no ACK, its bearing to the goal
unchanged, nothing counted in rx_errors), where the same sketch built with host commands answers
the GOAL and turns to it; the refused combinations are one line."""

from __future__ import annotations

import dataclasses
import time

import pytest
from click.testing import CliRunner
from helpers import one_line_error
from toolchain import hil_policy, require, require_file

from bvq.boards import get_board
from bvq.cli import main
from bvq.codegen.export import ExportOptions, export
from bvq.codegen.telemetry import TelemetryOptions
from bvq.telemetry import codec
from bvq.telemetry.codec import StreamDecoder
from bvq.telemetry.fields import GOAL
from bvq.telemetry.link import open_port

MEGA = get_board("arduino-mega")
#: the goal sent: 1 m to the right of the start pose, far from the profile's (ahead)
NEW_GOAL = (0, -1000)


def _read(ser, dec, n_tlm: int, timeout_s: float = 30.0):
    got, end = [], time.monotonic() + timeout_s
    while sum(p.name == "telemetry" for p in got) < n_tlm and time.monotonic() < end:
        got += dec.feed(ser.read(ser.in_waiting or 1))
    return got


@pytest.mark.toolchain
@pytest.mark.parametrize("host_commands", [True, False], ids=["host-commands", "no-host-commands"])
def test_a_robot_without_host_commands_ignores_a_goal(host_commands, tmp_path):
    require("avr-gcc", "arduino-builder", "gcc")
    require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")
    from bvq.verify.firmware import build
    from bvq.verify.runners.simavr import SimavrBoard
    from bvq.verify.tools import build_simavr_pty

    opts = ExportOptions(telemetry=dataclasses.replace(TelemetryOptions(), host_commands=host_commands))
    export(hil_policy(), MEGA.name, tmp_path / "fw", opts)
    elf = build(MEGA, tmp_path / "fw", "bvq_robot", tmp_path / "build")
    with SimavrBoard(build_simavr_pty(tmp_path / "pty"), MEGA.emulator.mcu, elf, tmp_path / "m.txt",
                     mv=(900, 1400)) as b:
        ser, dec = open_port(b.port, 115200), StreamDecoder()
        try:
            before = _read(ser, dec, 10)
            ser.write(codec.encode(GOAL, {"x_mm": NEW_GOAL[0], "y_mm": NEW_GOAL[1]}))
            after = _read(ser, dec, 25)
        finally:
            ser.close()
    bearing = lambda pkts: {p.values["bearing"] for p in pkts if p.name == "telemetry"}  # noqa: E731
    acks = [p for p in after if p.name == "ack"]
    last = [p.values for p in after if p.name == "telemetry"][-1]
    assert len(bearing(before)) == 1  # the robot stands still: one bearing to its goal
    if host_commands:
        assert acks and acks[0].values["of_type"] == GOAL.type_id
        assert bearing(after) - bearing(before)  # it turned to the new goal
    else:
        assert not acks and bearing(after) == bearing(before) and last["rx_errors"] == 0


def test_no_host_commands_is_refused_where_it_means_nothing(runner, tmp_path):
    r = runner.invoke(main, ["export", "--target", "arduino-uno", "-o", str(tmp_path / "a"), "--no-host-commands",
                             "--online-learning"])
    assert "not with --online-learning" in one_line_error(r)
    r = runner.invoke(main, ["export", "--target", "arduino-uno", "-o", str(tmp_path / "b"), "--no-host-commands",
                             "--no-telemetry"])
    assert "not with --no-telemetry" in one_line_error(r)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_the_receive_path_is_compiled_out():
    """Without host commands the link has no receiver, no frame handler and no HIL loop."""
    from bvq.codegen.export import render_files

    files, _ = render_files(hil_policy(), MEGA.name, ExportOptions(
        telemetry=dataclasses.replace(TelemetryOptions(), host_commands=False)))
    link = files["bvq_robot/bvq_link.c"]
    for gone in ("bvq_port_read", "bvq_tlm_rx_push", "hil_tick", "send_ack"):
        assert gone not in link, gone
    with_rx = render_files(hil_policy(), MEGA.name)[0]["bvq_robot/bvq_link.c"]
    assert all(x in with_rx for x in ("bvq_port_read", "bvq_tlm_rx_push", "hil_tick", "send_ack"))
