"""``bvq hil`` on the host side, against a stand-in board (tests/twin_board.py): the options a user
leaves out take the defaults every other command takes."""

from __future__ import annotations

from click.testing import CliRunner
from twin_board import TwinBoard

from bvq.cli import main
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import DEFAULT_POLICY
from bvq.telemetry import link


def test_hil_takes_the_shipped_policy_by_default(monkeypatch):
    """No --policy: the shipped one, as bvq export and bvq evaluate take it (the board runs it too,
    so the pure-Python run of the policy the command chose must match it tick for tick)."""
    monkeypatch.setattr(link, "Link", lambda port, baud: TwinBoard(pf.load(DEFAULT_POLICY)))
    res = CliRunner().invoke(main, ["hil", "--port", "twin", "--max-steps", "40"])
    assert res.exit_code == 0, res.output
    assert "hil: 40 ticks on twin" in res.output and "identical to the pure-Python run: 40/40 ticks" in res.output


def test_hil_refuses_a_policy_file_that_is_not_there(tmp_path):
    res = CliRunner().invoke(main, ["hil", "--port", "twin", "--policy", str(tmp_path / "none.json")])
    assert res.exit_code == 2 and "does not exist" in res.output


def test_hil_compares_a_calibrated_board_with_a_twin_that_reads_its_units(monkeypatch, tmp_path):
    """A board exported for a profile with Sharp curves reads each sensor through its unit's LUT;
    the pure-Python run `bvq hil --robot` compares it with must read them so too (it read the
    typical LUT before 3e2a9b8: with it this episode differs at tick 60, the first whose right Sharp
    reads nearer than the far plateau)."""
    from bvq.robot import load

    cal = tmp_path / "cal.toml"
    cal.write_text("[sensors.left.curve]\na = 31.0\nb = 1.2\nc = 0.02\n\n"
                   "[sensors.right.curve]\na = 22.0\nb = 3.0\nc = 0.15\n")
    board = TwinBoard(pf.load(DEFAULT_POLICY), robot=load(cal))
    assert board.pipe.lut_right  # the board reads two units
    monkeypatch.setattr(link, "Link", lambda port, baud: board)
    res = CliRunner().invoke(main, ["hil", "--port", "twin", "--robot", str(cal), "--max-steps", "100"])
    assert res.exit_code == 0, res.output
    assert "identical to the pure-Python run: 100/100 ticks" in res.output
