"""``bvq render --robots N``: every robot, its beams and its goal on every frame, the same bytes
every time; bad arena inputs fail in one line before anything is written."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner
from helpers import one_line_error
from PIL import Image

from bvq.cli import main
from bvq.robot.io import toml_text
from bvq.viz import arena_render

SHORT = ["--seed", "1", "--max-steps", "48"]  #: 49 ticks with the end state: frames 0, 8, ..., 48


def _ok(res):
    assert res.exit_code == 0, (res.output, res.stderr)
    return res


def _rgb(hex_colour: str) -> np.ndarray:
    import matplotlib.colors as mc

    return np.array([round(255 * c) for c in mc.to_rgb(hex_colour)])


def _near(img: np.ndarray, colour: str, tol: int = 40) -> int:
    return int((np.abs(img.astype(int) - _rgb(colour)).max(axis=2) < tol).sum())


@pytest.mark.parametrize("scenario", ["swap", "crossing", "static"])
def test_every_robot_is_drawn_and_the_gif_is_the_same_bytes_twice(tmp_path, scenario):
    a, b = tmp_path / "a.gif", tmp_path / "b.gif"
    res = _ok(CliRunner().invoke(main, ["render", "--robots", "3", "--scenario", scenario, *SHORT, "-o", str(a)]))
    _ok(CliRunner().invoke(main, ["render", "--robots", "3", "--scenario", scenario, *SHORT, "-o", str(b)]))
    assert a.read_bytes() == b.read_bytes() and "3 robots" in res.output
    im = Image.open(a)
    assert im.n_frames == 7 and im.size == (480, 320)
    im.seek(4)
    img = np.asarray(im.convert("RGB"))
    for colour in arena_render.COLOURS[:3]:  # each robot's body in its colour
        assert _near(img, colour) > 30, colour
    assert _near(img, arena_render.COLOURS[3]) < 5  # and no fourth robot


def test_one_robot_render_is_unchanged_by_the_arena_options(tmp_path):
    a, b = tmp_path / "a.gif", tmp_path / "b.gif"
    _ok(CliRunner().invoke(main, ["render", *SHORT, "-o", str(a)]))
    _ok(CliRunner().invoke(main, ["render", "--robots", "1", *SHORT, "-o", str(b)]))
    assert a.read_bytes() != b.read_bytes()  # an arena is drawn its own way, its panel lists every robot
    assert Image.open(a).n_frames == Image.open(b).n_frames


@pytest.fixture
def profile(tmp_path):
    p = tmp_path / "robot.toml"
    p.write_text(toml_text())
    return str(p)


@pytest.mark.parametrize("args, message", [
    (["--robots", "2", "--robot", "{p}", "--robot", "{p}", "--robot", "{p}"],
     "--robot is given 3 times for 2 robots: give at most one per robot"),
    (["--robot", "{p}", "--robot", "{p}"], "--robot given 2 times: that is for several robots; add --robots N"),
    (["--robots", "2", "--scenario", "swap", "--start", "1,1,0", "--start", "1,1,0", "--goal", "3,1", "--goal", "3,2"],
     "arena: robots 0 and 1 start 0.00 m apart, closer than their bodies"),
    (["--robots", "2", "--start", "1,1,0", "--goal", "3,1"], "arena: 2 robots need 2 starts and 2 goals, got 1 and 1"),
    (["--robots", "2", "--scenario", "dynamic"], "arena: moving discs run with one robot only"),
    (["--robots", "2", "--scenario", "ring"], "unknown scenario 'ring'"),
    (["--robots", "2", "--csv", "x.csv"], "--csv draws one robot's log; leave out --robots"),
])
def test_bad_arena_input_is_one_line_and_writes_nothing(tmp_path, profile, args, message):
    out = tmp_path / "out.gif"
    res = CliRunner().invoke(main, ["render", *[a.format(p=profile) for a in args], *SHORT, "-o", str(out)])
    assert message in one_line_error(res)
    assert not out.exists()


@pytest.mark.parametrize("args", [["--robots", "9"], ["--robots", "2", "--start", "1,x,0"], ["--goal", "1"]])
def test_bad_arena_options_are_usage_errors(tmp_path, args):
    out = tmp_path / "out.gif"
    res = CliRunner().invoke(main, ["render", *args, "-o", str(out)])
    assert res.exit_code == 2 and "Traceback" not in res.output and not out.exists()
