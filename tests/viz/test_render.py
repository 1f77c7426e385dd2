"""``bvq render`` and ``bvq hil --gif``: a watchable episode, the same bytes every time, from a
simulation, a HIL run or a telemetry log; bad outputs fail before any work, in one line."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
from pathlib import Path

import pytest
from click.testing import CliRunner
from helpers import one_line_error
from PIL import Image

from bvq.cli import main
from bvq.viz import render, sources

ROOT = Path(__file__).resolve().parents[2]
LOG = ROOT / "docs" / "monitor_log.csv"
SHORT = ["--seed", "2", "--max-steps", "40"]  #: 40 ticks and the end state: frames 0, 8, ..., 40


def _ok(res):
    assert res.exit_code == 0, (res.output, res.stderr)
    return res


def _gif(path) -> Image.Image:
    im = Image.open(path)
    assert im.format == "GIF" and im.size == (render.WIDTH_PX, render.HEIGHT_PX)
    return im


def test_a_short_episode_is_a_small_gif_with_one_frame_per_8_ticks_and_the_same_bytes_twice(tmp_path):
    a, b = tmp_path / "a.gif", tmp_path / "b.gif"
    _ok(CliRunner().invoke(main, ["render", *SHORT, "-o", str(a)]))
    _ok(CliRunner().invoke(main, ["render", *SHORT, "-o", str(b)]))
    assert a.read_bytes() == b.read_bytes()
    im = _gif(a)
    assert im.n_frames == 6 and im.info["loop"] == 0
    assert im.info["duration"] == 40  # 25 fps
    im.seek(5)
    assert im.info["duration"] == 1500  # the end is held
    assert a.stat().st_size < 200_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.gif", "b.gif"]  # no temporary left


def test_every_controller_can_be_drawn(tmp_path):
    """Any registered controller can drive, also one without a state or an action (the classical BV)."""
    out = tmp_path / "bv.gif"
    res = _ok(CliRunner().invoke(main, ["render", "--controller", "classical_bv", *SHORT, "--every", "20",
                                        "-o", str(out)]))
    assert "3 frames" in res.output and _gif(out).n_frames == 3


def _red(img) -> int:
    return int(((img[:, :, 0] > 200) & (img[:, :, 1] < 60) & (img[:, :, 2] < 60)).sum())


def test_a_contact_on_a_skipped_tick_still_outlines_the_next_drawn_one():
    rec = _short_recording()
    assert not any(f.flags & 1 for f in rec.frames)
    rec.frames[5] = rec.frames[5]._replace(flags=1)
    drawn = list(render.render(rec, 8))  # ticks 0, 8, 16, ...
    assert _red(drawn[0]) == 0 and _red(drawn[1]) > 20 and _red(drawn[2]) == 0


def _short_recording():
    from dataclasses import replace

    from bvq.boards import target_of
    from bvq.controllers.qbv import QBV
    from bvq.pipeline import policy as pf
    from bvq.pipeline.defaults import DEFAULT_POLICY
    from bvq.sim import World, load_config

    pol = pf.load(DEFAULT_POLICY)
    world = World(replace(load_config("static"), max_steps=40), pol.pipeline(target_of("arduino-mega")))
    return sources.simulate(QBV.from_policy(pol, quantized=True), world, 2, "t")


def test_the_recorder_sees_each_decision_and_the_end_state():
    from bvq.boards import target_of
    from bvq.controllers.qbv import QBV
    from bvq.pipeline import policy as pf
    from bvq.pipeline.defaults import DEFAULT_POLICY
    from bvq.sim import World, load_config

    pol = pf.load(DEFAULT_POLICY)
    qbv = QBV.from_policy(pol, quantized=True)
    world = World(load_config("static"), pol.pipeline(target_of("arduino-mega")))
    rec = sources.simulate(qbv, world, 0, "t")  # layout 0: the shipped policy touches once, then arrives
    assert len(rec.frames) == world.steps + 1 and rec.frames[-1].reached
    assert [f.tick for f in rec.frames[:3]] == [0, 1, 2]
    assert rec.frames[-1].contacts == world.collisions >= 1  # this episode touches an obstacle
    touching = [f for f in rec.frames if f.flags & 1]
    assert touching and all(f.contact_points for f in touching)
    assert rec.scene.action_names[rec.frames[0].action] and len(rec.scene.rays) == 2
    (face, look), _ = rec.scene.rays
    assert math.hypot(*face) == pytest.approx(0.09) and math.hypot(*look) == pytest.approx(1.0)  # on the rim


@pytest.mark.skipif(shutil.which("ffmpeg") is None and os.environ.get("CI") != "true",
                    reason="ffmpeg is not installed (CI installs it and fails without)")
def test_mp4_with_ffmpeg_is_h264_and_the_same_bytes_twice(tmp_path):
    assert shutil.which("ffmpeg"), "CI=true: ffmpeg must be installed"
    a, b = tmp_path / "a.mp4", tmp_path / "b.mp4"
    _ok(CliRunner().invoke(main, ["render", *SHORT, "-o", str(a)]))
    _ok(CliRunner().invoke(main, ["render", *SHORT, "-o", str(b)]))
    data = a.read_bytes()
    assert data == b.read_bytes() and data[4:8] == b"ftyp"
    if shutil.which("ffprobe"):
        probe = subprocess.run(["ffprobe", "-v", "error", "-select_streams", "v:0", "-count_frames", "-show_entries",
                                "stream=codec_name,width,height,nb_read_frames", "-of", "csv=p=0", str(a)],
                               capture_output=True, text=True, check=True)
        assert probe.stdout.strip() == "h264,480,320,43"  # 6 frames + the last held 1.5 s at 25 fps


def test_mp4_without_ffmpeg_is_one_line_before_any_work(tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    monkeypatch.setattr(sources, "simulate", _no_work)
    res = CliRunner().invoke(main, ["render", *SHORT, "-o", str(tmp_path / "a.mp4")])
    assert "needs ffmpeg" in one_line_error(res)
    assert list(tmp_path.iterdir()) == []


def test_the_committed_monitor_log_renders(tmp_path):
    out = tmp_path / "log.gif"
    res = _ok(CliRunner().invoke(main, ["render", "--csv", str(LOG), "--every", "10", "-o", str(out)]))
    assert "300 ticks" in res.output
    assert _gif(out).n_frames == 31  # ticks 0, 10, ..., 290 and the last


def test_a_log_renders_with_a_policy_fitted_to_a_robot(tmp_path):
    """``--policy`` naming a gate over a robot's own BV (``gate-b<base>-g<goal>``) draws its log."""
    from bvq.pipeline.policy import save
    from bvq.verify.random_policy import make

    save(make("wide-memory", "gate-b0.8-g0.2", seed=3), tmp_path / "fitted.json")
    out = tmp_path / "log.gif"
    _ok(CliRunner().invoke(main, ["render", "--csv", str(LOG), "--every", "100", "--policy",
                                  str(tmp_path / "fitted.json"), "-o", str(out)]))
    assert _gif(out).n_frames == 4


def test_a_log_with_pose_columns_draws_the_track():
    from bvq.sim import World, load_config
    from bvq.telemetry.csvlog import read_log

    cols = read_log(LOG)
    n = len(cols["seq"])
    cols.update(x_mm=[1000.0 + 5 * i for i in range(n)], y_mm=[500.0] * n, heading=[16384.0] * n)
    scene = sources.log_scene(World(load_config("static")), ("a", "b", "c", "d"), 255, "posed")
    rec = sources.from_columns(cols, scene)
    assert rec.frames[2].pose == pytest.approx((1.01, 0.5, 1.5707963))
    frames = list(render.render(rec, 100))
    assert len(frames) == 4 and frames[0].shape == (320, 480, 3)
    assert (frames[0] != frames[-1]).any()


def _no_work(*a, **k):
    raise AssertionError("the output should have been refused before any work")


@pytest.mark.parametrize("name,needle", [
    ("no/e.gif", "its folder does not exist"),
    ("e.png", "writes GIF or MP4; name it *.gif or *.mp4"),
    ("f.txt/e.gif", "is a file, not a folder"),
    (".", "is a folder"),
    ("log.csv", "is also --csv"),
])
def test_bad_outputs_fail_before_any_work(tmp_path, monkeypatch, name, needle):
    monkeypatch.setattr(sources, "simulate", _no_work)
    monkeypatch.setattr(sources, "from_log", _no_work)
    (tmp_path / "f.txt").write_text("x")
    shutil.copy(LOG, tmp_path / "log.csv")
    before = sorted(os.listdir(tmp_path))
    monkeypatch.chdir(tmp_path)
    extra = ["--csv", "log.csv"] if name == "log.csv" else SHORT
    res = CliRunner().invoke(main, ["render", *extra, "-o", name])
    assert needle in one_line_error(res)
    assert sorted(os.listdir(tmp_path)) == before


def test_a_log_with_simulation_options_is_refused(tmp_path):
    res = CliRunner().invoke(main, ["render", "--csv", str(LOG), "--controller", "dwa", "-o", str(tmp_path / "a.gif")])
    assert "--csv draws a recorded log" in one_line_error(res)


def FakeBoard(port=None, baud=None):
    """``bvq hil``'s Link, replaced by a stand-in board running the Python twin (tests/twin_board.py):
    this test is about the GIF of a HIL run, not the firmware."""
    from twin_board import TwinBoard

    from bvq.pipeline import policy as pf
    from bvq.pipeline.defaults import DEFAULT_POLICY

    return TwinBoard(pf.load(DEFAULT_POLICY))


def test_hil_gif_draws_the_boards_episode(tmp_path, monkeypatch):
    from bvq.pipeline.defaults import DEFAULT_POLICY
    from bvq.telemetry import link

    monkeypatch.setattr(link, "Link", FakeBoard)
    out = tmp_path / "hil.gif"
    res = _ok(CliRunner().invoke(main, ["hil", "--port", "fake", "--policy", str(DEFAULT_POLICY), *SHORT,
                                        "--gif", str(out)]))
    assert "identical to the pure-Python run: 40/40" in res.output and "drew 6 frames" in res.output
    assert _gif(out).n_frames == 6
    sim = tmp_path / "sim.gif"
    _ok(CliRunner().invoke(main, ["render", *SHORT, "-o", str(sim)]))
    assert _frames(out) == _frames(sim)  # the same episode; only the title differs


def _frames(path) -> list[bytes]:
    """Each frame's pixels but the title's (the top of the panel on the right)."""
    im = Image.open(path)
    out = []
    for k in range(im.n_frames):
        im.seek(k)
        rgb = im.convert("RGB")
        out.append(rgb.crop((0, 0, 320, 320)).tobytes() + rgb.crop((320, 40, 480, 320)).tobytes())
    return out


def test_hil_gif_bad_output_fails_before_the_port_opens(tmp_path, monkeypatch):
    from bvq.pipeline.defaults import DEFAULT_POLICY
    from bvq.telemetry import link

    monkeypatch.setattr(link, "Link", _no_work)
    res = CliRunner().invoke(main, ["hil", "--port", "fake", "--policy", str(DEFAULT_POLICY),
                                    "--gif", str(tmp_path / "h.mp4")])
    assert "writes GIF; name it *.gif" in one_line_error(res)
