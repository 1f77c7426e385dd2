"""``bvq emulate`` as a user runs it: a real process that builds the firmware, starts the board's
emulator with its UART on a pty and prints the port; ``bvq monitor --port`` and ``bvq hil --port``
then work against it as against a board, and Ctrl-C stops it and its emulator."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from click.testing import CliRunner
from helpers import start_emulator
from toolchain import require, require_file

from bvq.boards import all_boards
from bvq.cli import main
from bvq.pipeline.defaults import DEFAULT_POLICY

#: one board per distinct emulated MCU (the Nano runs the Uno's atmega328p)
BOARDS, _seen = [], set()
for _b in all_boards():
    if _b.emulator is not None and _b.emulator not in _seen:
        _seen.add(_b.emulator)
        BOARDS.append(_b)


def _need(board):
    require(*board.build.tools)
    if board.core_cc.harness == "avr":  # simavr (the ATtiny85's decodes its software UART itself)
        require("gcc")
        require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")
    else:
        require("qemu-system-arm", "make")


@pytest.mark.toolchain
@pytest.mark.parametrize("board", BOARDS, ids=lambda b: b.name)
def test_monitor_and_hil_against_an_emulated_board(board):
    _need(board)
    proc, port = start_emulator(["--target", board.name])
    try:
        r = CliRunner().invoke(main, ["monitor", "--port", port, "--frames", "50", "--duration", "30", "--no-live"])
        assert r.exit_code == 0, r.output
        line = next(ln for ln in r.output.splitlines() if "frames (" in ln)
        assert "(50 telemetry)" in line and " 0 CRC errors" in line and " 0 dropped" in line, line
        if board.hears_host:  # a TX-only link (the ATtiny85) refuses HIL: test_attiny85 checks how
            r = CliRunner().invoke(main, ["hil", "--port", port, "--target", board.name, "--policy",
                                          str(DEFAULT_POLICY), "--seed", "2", "--max-steps", "120"])
            assert r.exit_code == 0, r.output
            assert "identical to the pure-Python run: 120/120 ticks" in r.output
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert "emulate: stopped" in err
    # the emulator went with it
    left = subprocess.run(["pgrep", "-f", port], capture_output=True, text=True).stdout.strip()
    assert not left, left


@pytest.mark.toolchain
def test_missing_emulator_names_the_package(tmp_path):
    """A PATH with the board's compilers but no emulator (a real lookup, not a stub)."""
    qemu = next(b for b in BOARDS if b.emulator.kind == "qemu")
    _need(qemu)
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    for tool in (*qemu.build.tools, "gcc"):
        path = subprocess.run(["which", tool], capture_output=True, text=True).stdout.strip()
        os.symlink(path, bin_ / tool)
    env = {**os.environ, "PATH": str(bin_)}
    r = subprocess.run([sys.executable, "-m", "bvq", "emulate", "--target", qemu.name], capture_output=True, text=True,
                       env=env, timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "needs qemu-system-arm" in r.stderr and f"apt-get install {qemu.emulator.package}" in r.stderr


def test_emulate_refuses_what_it_cannot_do(tmp_path):
    r = CliRunner().invoke(main, ["emulate", "--target", "c-header"])
    assert r.exit_code == 2 and "c-header" in r.output  # a bare core has nothing to run
    (tmp_path / "k").mkdir()
    (tmp_path / "k" / "mine").write_text("x")
    r = CliRunner().invoke(main, ["emulate", "--keep", str(tmp_path / "k")])
    assert r.exit_code == 2 and len(r.output.strip().splitlines()) == 1
    assert (tmp_path / "k" / "mine").read_text() == "x"
