"""``bvq hil --port P1 --port P2 ...`` on the host side, against stand-in boards (tests/twin_board.py)
of mixed targets: every board's run is the Python run tick for tick, a lying board is named, the
GIF shows every robot; bad input is one line before any port opens."""

from __future__ import annotations

from dataclasses import replace

import pytest
from click.testing import CliRunner
from helpers import one_line_error
from PIL import Image
from twin_board import TwinBoard

from bvq.cli import main
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import DEFAULT_POLICY
from bvq.robot import DEFAULT
from bvq.telemetry import link

BLUE_PILL = replace(DEFAULT, board=replace(DEFAULT.board, name="stm32f103", pins={}))


@pytest.fixture
def twins(monkeypatch):
    """Port -> stand-in board: 'mega' and 'mega2' run the Mega's tick, 'pill' the Blue Pill's."""
    pol = pf.load(DEFAULT_POLICY)
    made = {"mega": TwinBoard(pol), "mega2": TwinBoard(pol), "pill": TwinBoard(pol, BLUE_PILL),
            "liar": TwinBoard(pol, duty_scale=-1)}
    opened = []

    def open_link(port, baud):
        opened.append(port)
        return made[port]

    monkeypatch.setattr(link, "Link", open_link)
    return opened


def test_three_boards_of_two_targets_match_python_tick_for_tick_and_draw_every_robot(twins, tmp_path):
    gif = tmp_path / "arena.gif"
    res = CliRunner().invoke(main, ["hil", "--port", "mega", "--port", "pill", "--port", "mega2", "--target",
                                    "arduino-mega", "--target", "stm32f103", "--target", "arduino-mega",
                                    "--scenario", "swap", "--seed", "2", "--max-steps", "120", "--gif", str(gif)])
    assert res.exit_code == 0, (res.output, res.stderr)
    for k, port in enumerate(("mega", "pill", "mega2")):
        assert f"hil: board {k} on {port}: 120 ticks" in res.output
    assert "every board identical to the pure-Python run: 120/120, 120/120, 120/120 ticks" in res.output
    im = Image.open(gif)
    assert im.n_frames == 16 and im.size == (480, 320)
    assert twins == ["mega", "pill", "mega2"]


def test_a_board_that_decides_otherwise_is_named(twins):
    res = CliRunner().invoke(main, ["hil", "--port", "mega", "--port", "liar", "--scenario", "crossing",
                                    "--max-steps", "30"])
    line = one_line_error(res)
    assert "board 1 on liar: HIL and Python runs differ at tick 0" in line


@pytest.mark.parametrize("args, message", [
    (["--port", "mega", "--port", "mega"], "--port mega is given twice: each board needs its own port"),
    (["--port", "mega", "--port", "pill", "--target", "arduino-mega", "--target", "stm32f103", "--target",
      "arduino-uno"], "--target is given 3 times for 2 robots: give one, or one per robot"),
    (["--port", "mega", "--port", "pill", "--online-learning", "2"], "--online-learning drives one board"),
    (["--port", "mega", "--port", "pill", "--scenario", "dynamic"], "arena: moving discs run with one robot only"),
    (["--port", "mega", "--target", "arduino-mega", "--target", "stm32f103"],
     "--robot and --target are given once per board"),
    (["--port", "mega", "--port", "pill", "--gif", "x.png"], "--gif x.png"),
])
def test_bad_input_is_one_line_before_any_port_opens(twins, tmp_path, args, message):
    res = CliRunner().invoke(main, ["hil", *args, "--max-steps", "10"])
    assert message in one_line_error(res)
    assert twins == []


def test_more_robot_profiles_than_boards_is_one_line(twins, tmp_path):
    from bvq.robot.io import toml_text

    p = tmp_path / "robot.toml"
    p.write_text(toml_text())
    res = CliRunner().invoke(main, ["hil", "--port", "mega", "--port", "pill", *["--robot", str(p)] * 3])
    assert "--robot is given 3 times for 2 robots" in one_line_error(res) and twins == []


def test_a_calibrated_board_in_the_arena_matches_a_twin_that_reads_its_units(monkeypatch, tmp_path):
    """Each board's Python twin reads its own profile's unit LUTs (as the board exported for it):
    one calibrated Mega beside an uncalibrated one, both identical tick for tick (planted: the
    arena's twins on the typical LUT make the calibrated board differ)."""
    from bvq.robot import load

    cal = tmp_path / "cal.toml"
    cal.write_text("[sensors.left.curve]\na = 31.0\nb = 1.2\nc = 0.02\n\n"
                   "[sensors.right.curve]\na = 22.0\nb = 3.0\nc = 0.15\n")
    pol = pf.load(DEFAULT_POLICY)
    made = {"cal": TwinBoard(pol, load(cal)), "mega": TwinBoard(pol)}
    monkeypatch.setattr(link, "Link", lambda port, baud: made[port])
    plain = tmp_path / "plain.toml"
    plain.write_text("")  # the shipped profile
    res = CliRunner().invoke(main, ["hil", "--port", "cal", "--port", "mega", "--robot", str(cal), "--robot",
                                    str(plain), "--scenario", "swap", "--seed", "2", "--max-steps", "300"])
    assert res.exit_code == 0, (res.output, res.stderr)
    assert "every board identical to the pure-Python run: 300/300, 300/300 ticks" in res.output
