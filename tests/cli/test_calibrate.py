"""`bvq calibrate` for the Sharps: --from-csv fits measured rows; --port walks the user through
the distances against a board (here a fake one on a real pty, answering SENSORS_REQ as the
firmware does); every bad input is one line naming the point, and the profile is untouched."""

from __future__ import annotations

import os
import re
import select
import subprocess
import sys
import threading
import time
import tomllib

import pytest
from helpers import one_line_error

from bvq.boards import target_of
from bvq.cli import main
from bvq.pipeline.sharp import Curve
from bvq.robot import load
from bvq.robot.curve import units
from bvq.robot.curve_fit import DEFAULT_CM, SIDES, Point, csv_text
from bvq.telemetry.codec import StreamDecoder, encode

MEGA = target_of("arduino-mega")
UNITS = {"left": Curve(31.0, 1.2, 0.02), "right": Curve(22.0, 3.0, 0.15)}


def code(side: str, cm: float) -> int:
    return MEGA.adc_code(UNITS[side].voltage(cm))


def rows(skip=(), **override) -> list[Point]:
    out = []
    for s in SIDES:
        for cm in DEFAULT_CM:
            if (s, cm) not in skip:
                out.append(Point(s, cm, override.get(f"{s}{cm:g}", code(s, cm)), 25))
    return out


def write(tmp_path, points, name="m.csv"):
    p = tmp_path / name
    p.write_text(csv_text(points))
    return str(p)


def test_from_csv_fits_each_unit_prints_every_residual_and_writes_the_curves(runner, tmp_path):
    robot = tmp_path / "robot.toml"
    robot.write_text('# my robot\nname = "mine"\n\n[sensors.left]\nmount_deg = 15.0\n')
    r = runner.invoke(main, ["calibrate", "--from-csv", write(tmp_path, rows()), "--robot", str(robot)])
    assert r.exit_code == 0, r.output + r.stderr
    assert len(re.findall(r"mV +\d+\.\d\d cm", r.output)) == 16  # every point, both sensors
    text = robot.read_text()
    assert text.startswith("# my robot\n") and "[sensors.left.curve]" in text and "[sensors.right.curve]" in text
    left, right = units(load(robot).sensors)
    for got, want in ((left, UNITS["left"]), (right, UNITS["right"])):
        for cm in (10, 30, 80):  # the fitted curve is the unit's, to a code's worth
            assert abs(got.far(cm) - want.far(cm)) < 0.006, (cm, got, want)
    # a second run replaces the tables (TOML allows each once)
    assert runner.invoke(main, ["calibrate", "--from-csv", write(tmp_path, rows()), "--robot", str(robot)]).exit_code == 0
    assert robot.read_text().count("[sensors.left.curve]") == 1
    out = tmp_path / "fw"
    r = runner.invoke(main, ["export", "--target", "c-header", "--robot", str(robot), "-o", str(out)])
    assert r.exit_code == 0, r.stderr  # the shipped policy, untrained: a curve is not in the geometry hash
    assert "bvq_mm_r(adc_r)" in (out / "bvq_policy.c").read_text()


@pytest.mark.parametrize("bad, msg", [
    (rows(skip={("right", cm) for cm in DEFAULT_CM}), "no points for the right sensor: measure both"),
    (rows(skip={("left", cm) for cm in (15, 30, 50, 80)}), "left: 4 distances"),
    (rows(left50=160), "left at 50 cm: code 160.0 is not below 158.0 at 40 cm: the far branch must fall"),
    (rows(right10=1023), "right at 10 cm: code 1023.0 is at the ADC's rail"),
    (rows(left40=190), "left at 40 cm: the fit reads it back as"),
])
def test_a_bad_point_set_is_one_line_naming_the_point_and_the_profile_is_untouched(runner, tmp_path, bad, msg):
    robot = tmp_path / "robot.toml"
    robot.write_text('name = "mine"\n')
    if msg.startswith("left: 4"):
        bad = [p for p in bad if p.side == "right"] + [p for p in bad if p.side == "left"][:3]
        msg = "left: 3 distances (10, 20, 40 cm); a fit needs at least 4"
    r = runner.invoke(main, ["calibrate", "--from-csv", write(tmp_path, bad), "--robot", str(robot)])
    assert msg in one_line_error(r)
    assert robot.read_text() == 'name = "mine"\n'


def test_a_malformed_csv_is_one_line(runner, tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("side,cm,adc\nleft,ten,300\n")
    assert "line 2: want side,cm,adc" in one_line_error(runner.invoke(main, ["calibrate", "--from-csv", str(p), "-o",
                                                                            str(tmp_path / "o.toml")]))
    p.write_text("side,cm,adc\nmiddle,10,300\n")
    assert "side 'middle' is not left or right" in one_line_error(
        runner.invoke(main, ["calibrate", "--from-csv", str(p), "-o", str(tmp_path / "o.toml")]))
    assert not (tmp_path / "o.toml").exists()


# -- against a board on a pty -----------------------------------------------------------------

class FakeBoard(threading.Thread):
    """Answers SENSORS_REQ with one SENSORS frame per 20 ms tick, the codes of UNITS at
    ``cm``; after ``answers`` requests it stops answering (a board unplugged)."""

    def __init__(self, answers: int = 10_000):
        super().__init__(daemon=True)
        self.master, slave = os.openpty()
        self.port = os.ttyname(slave)
        self.cm, self.answers, self.left, self.stop = 30.0, answers, 0, threading.Event()

    def run(self):
        dec, t_ms = StreamDecoder(), 0
        while not self.stop.is_set():
            if select.select([self.master], [], [], 0.02)[0]:
                for pkt in dec.feed(os.read(self.master, 256)):
                    if pkt.name == "sensors_req" and pkt.values["ticks"]:  # a stop is not an answer
                        self.answers -= 1
                        self.left = pkt.values["ticks"] if self.answers >= 0 else 0
            t_ms += 20
            if self.left:
                self.left -= 1
                os.write(self.master, encode("sensors", {"left": self.left, "time_ms": t_ms,
                                                         "adc_l": code("left", self.cm),
                                                         "adc_r": code("right", self.cm)}))


def drive(board: FakeBoard, args: list[str]) -> tuple[int, str]:
    """Run `bvq calibrate` as a user would: at each prompt move the target, then press Enter."""
    p = subprocess.Popen([sys.executable, "-m", "bvq", "calibrate", "--port", board.port, *args], text=True,
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, bufsize=1)
    out = []
    for line in p.stdout:
        out.append(line)
        if m := re.search(r"put the flat target ([\d.]+) cm", line):
            board.cm = float(m.group(1))
            time.sleep(0.05)
            p.stdin.write("\n")
            p.stdin.flush()
    p.wait(60)
    return p.returncode, "".join(out) + p.stderr.read()


def test_a_port_gone_silent_keeps_the_points_and_resume_finishes(tmp_path):
    robot = tmp_path / "robot.toml"
    robot.write_text('name = "mine"\n')
    board = FakeBoard(answers=3)  # three distances, then silence
    board.start()
    try:
        rc, out = drive(board, ["--robot", str(robot)])
    finally:
        board.stop.set()
    assert rc == 2 and f"{board.port} went silent at 30 cm" in out, out
    err = [ln for ln in out.splitlines() if ln.startswith("bvq: error:")]
    assert len(err) == 1 and "the 3 distances measured are in" in err[0] and "--resume" in err[0], out
    assert robot.read_text() == 'name = "mine"\n'  # untouched
    points = tmp_path / "robot.points.csv"
    assert points.read_text().count("\n") == 1 + 2 * 3
    board = FakeBoard()
    board.start()
    try:
        rc, out = drive(board, ["--robot", str(robot), "--resume"])
    finally:
        board.stop.set()
    assert rc == 0, out
    assert out.count("put the flat target") == len(DEFAULT_CM) - 3  # only what the file lacked
    cal = tomllib.loads(robot.read_text())["sensors"]
    assert abs(Curve(**cal["right"]["curve"]).far(50) - UNITS["right"].far(50)) < 0.006


def test_a_points_file_left_over_needs_resume(runner, tmp_path):
    (tmp_path / "robot.points.csv").write_text("side,cm,adc\n")
    (tmp_path / "robot.toml").write_text("")
    r = runner.invoke(main, ["calibrate", "--port", "/dev/null", "--robot", str(tmp_path / "robot.toml")])
    assert "exists (--resume continues from it" in one_line_error(r)


def test_a_calibrated_profile_learns_no_sharp_floor_on_top(runner, tmp_path):
    """The floor would correct an already calibrated unit again: --online-learning needs --no-floor."""
    robot = tmp_path / "robot.toml"
    robot.write_text("")
    assert runner.invoke(main, ["calibrate", "--from-csv", write(tmp_path, rows()), "--robot", str(robot)]).exit_code == 0
    args = ["export", "--target", "arduino-mega", "--robot", str(robot), "--online-learning", "-o", str(tmp_path / "fw")]
    assert "export with --no-floor" in one_line_error(runner.invoke(main, args))
    assert not (tmp_path / "fw").exists()
    r = runner.invoke(main, [*args, "--no-floor"])
    assert r.exit_code == 0, r.stderr
