"""The docs' example outputs stay true: each test runs the command a doc shows and compares what it
prints with the doc's text (read from the doc, so editing either without the other fails).

* docs/telemetry.md, "The contract, and its proof": ``bvq emulate --target arduino-mega`` and the
  ``bvq hil`` episode shown, both lines; only the round-trip times (the host's load) are not
  compared.
* docs/firmware.md, the Uno's timer-1 refusal; docs/firmware.md, "Flashing": the missing port.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest
from click.testing import CliRunner
from helpers import one_line_error
from toolchain import require, require_file

from bvq.boards import get_board
from bvq.cli import main
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy

DOCS = Path(__file__).resolve().parents[2] / "docs"
#: the round-trip times of a HIL summary: the host's, not the board's
ROUND_TRIP = re.compile(r"round trip median [\d.]+ ms, max [\d.]+ ms")


def _flat(text: str) -> str:
    return " ".join(text.split())


def _hil_example() -> tuple[list[str], list[str]]:
    """The telemetry doc's ``bvq hil`` command (its arguments) and its two output lines."""
    text = (DOCS / "telemetry.md").read_text()
    block = re.search(r"```\n\$ bvq emulate --target arduino-mega &.*?\n```", text, re.S).group(0)
    lines = block.splitlines()[1:-1]
    cmd = next(ln for ln in lines if ln.startswith("$ bvq hil "))
    return shlex.split(cmd[len("$ bvq "):]), [ln for ln in lines if ln.startswith("hil: ")]


@pytest.mark.toolchain
def test_the_hil_example_prints_what_telemetry_md_shows(tmp_path):
    require("avr-gcc", "arduino-builder", "gcc")
    require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")
    from bvq.hil import emulate

    args, want = _hil_example()
    assert len(want) == 2, want
    board = get_board("arduino-mega")
    with emulate.running(board, pf.load(resolve_policy(None)), tmp_path) as port:
        args = [port if a.startswith("/dev/pts/") else a for a in args]
        r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    got = [ln for ln in r.output.splitlines() if ln.startswith("hil: ")]
    doc_port = re.search(r"on (/dev/pts/\d+)", want[0]).group(1)
    norm = lambda s: ROUND_TRIP.sub("round trip ...", s.replace(port, doc_port))  # noqa: E731
    assert [norm(g) for g in got] == [norm(w) for w in want]


def test_the_uno_timer_refusal_is_what_firmware_md_quotes(runner, tmp_path):
    text = _flat((DOCS / "firmware.md").read_text())
    quoted = re.search(r"`export` refuses them: `(arduino-uno: PWM on pins 9, 10 [^`]*)`", text).group(1)
    r = runner.invoke(main, ["export", "--target", "arduino-uno", "--pwm-left", "9", "-o", str(tmp_path / "fw")])
    assert one_line_error(r).startswith(f"bvq: error: {quoted}")


def test_the_missing_port_is_what_firmware_md_quotes(runner):
    text = _flat((DOCS / "firmware.md").read_text())
    quoted = re.search(r"a port that does not exist \(`(--port /dev/ttyACM9: [^`]*)`\)", text).group(1)
    r = runner.invoke(main, ["flash", "--port", "/dev/ttyACM9", "--target", "arduino-uno", "--with", "avrdude"])
    if "needs avrdude" in r.output:
        require("avrdude")
    assert one_line_error(r) == f"bvq: error: {quoted}"
