"""The robot profile: `bvq robot init` writes the defaults commented, `check` reads them back,
every impossible robot is one line naming the key, and a policy records the geometry it learned."""

from __future__ import annotations

import re
import tomllib
from dataclasses import replace
from pathlib import Path

import pytest
from click.testing import CliRunner
from helpers import one_line_error

from bvq.cli import main
from bvq.controllers.geometry import robot_params
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline import wheel_dir
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import DEFAULT, load, robot_for, toml_text
from bvq.robot.profile import RobotProfile, odo_params
from bvq.sim.config import load_config
from bvq.settings import to_dict
from bvq.sim.world import World


def test_init_writes_the_defaults_commented_and_check_reads_them_back(tmp_path):
    out = tmp_path / "robot.toml"
    r = CliRunner().invoke(main, ["robot", "init", "-o", str(out)])
    assert r.exit_code == 0, r.output
    text = out.read_text()
    assert text.count("\n# ") > 30 and "[sensors.left]" in text and "# enc_left_a = 2" in text
    assert load(out) == DEFAULT == RobotProfile()  # the file is the shipped robot
    r = CliRunner().invoke(main, ["robot", "check", str(out)])
    assert r.exit_code == 0 and "# ok: bvq-default on Arduino Mega 2560" in r.output
    assert "0.2524 mm per count" in r.output
    r = CliRunner().invoke(main, ["robot", "init", "-o", str(out)])
    assert "exists" in one_line_error(r)  # never overwrites without --force


#: (TOML, the key the one-line error must name)
BAD = [
    ("bogus = 1\n", "bogus"),
    ("[body]\nradius = 90\n", "body.radius"),
    ('[drive]\nwheelbase_mm = "wide"\n', "drive.wheelbase_mm"),
    ("[drive]\nwheelbase_mm = 200\n", "drive.wheelbase_mm"),  # wider than the 180 mm body
    ("[encoders]\ncounts_per_rev = 0\n", "encoders.counts_per_rev"),
    ("[encoders]\ncounts_per_rev = nan\n", "encoders.counts_per_rev"),
    ("[encoders]\ncounts_per_rev = 90000\n", "encoders.counts_per_rev"),  # too many counts per tick
    ('[encoders]\nkind = "optical"\n', "encoders.kind"),
    ("[sensors.left]\ninset_mm = 90\n", "sensors.left.inset_mm"),  # a sensor at the centre of the body
    ("[sensors.left]\ninset_mm = -5\n", "sensors.left.inset_mm"),  # a sensor outside the body
    ("[sensors.right]\nlook_deg = -120\n", "sensors.right.look_deg"),  # looking backwards
    ("[sensors.left]\nmount_deg = 80\nlook_deg = -20\n", "sensors.left.look_deg"),  # into the body
    ("[sensors.left]\nlook_deg = -30\n", "sensors.left.look_deg"),  # left of... the right one
    ("[sensors]\ncone_rays = 0\n", "sensors.cone_rays"),
    ('[sensors]\nbeam = "laser"\n', "sensors.beam"),
    ("[goal]\nx_mm = 40000\n", "goal.x_mm"),  # outside what the firmware can address
    ("[goal]\nx_mm = 100\n", "goal"),  # the robot starts inside it
    ("[goal]\nstop_mm = 300\n", "goal.stop_mm"),
    ('[board]\nname = "esp32"\n', "esp32"),
    ('[board]\nname = "c-header"\n', "board.name"),
    ("[board.pins]\npwm_left = 22\n", "pins.pwm_left 22"),
    ("[board.pins]\nin1_left = 5\n", "pin 5 given twice"),  # clashes with the PWM pin
    ("[board.pins]\nenc_left_a = 30\n", "pins.enc_left_a 30"),  # no external interrupt there
    ('[board]\nname = "teensy"\n', "board.name 'teensy'"),
    ('[drive]\ndriver = "l298n"\n[board.pins]\nstby = 26\n', "an L298N has no standby input"),
    ("[board.pins]\nenc_left_b = 22\n", "pin 22 given twice"),
    ('[board]\nname = "stm32f103"\n[encoders]\nkind = "single"\n', "single encoders are not supported"),
    ('[board]\nname = "stm32f103"\n[board.pins]\npwm_left = 1\n', "its pins are fixed"),
    ("[odometry]\ntrack_mm = 300\n", "odometry.track_mm"),  # a calibration 100 % off the drive's
    ("[odometry]\nwheel_radius_left_mm = -1\n", "odometry.wheel_radius_left_mm"),
    ("[bumper]\nodometry_share = 1.5\n", "bumper.odometry_share"),
    ('[bumper]\nfitted = "yes"\n', "bumper.fitted"),
]


@pytest.mark.parametrize("text, key", BAD, ids=[k for _, k in BAD])
def test_an_impossible_robot_is_one_line(tmp_path, text, key):
    p = tmp_path / "r.toml"
    p.write_text(text)
    with pytest.raises(BvqError) as e:
        load(p)
    msg = str(e.value)
    assert key in msg and "\n" not in msg, msg
    r = CliRunner().invoke(main, ["robot", "check", str(p)])
    assert key in one_line_error(r)


def test_a_robot_without_encoders_and_an_uno(tmp_path):
    p = tmp_path / "r.toml"
    p.write_text('[encoders]\nkind = "none"\ncounts_per_rev = 0\n[board]\nname = "arduino-uno"\n')
    r = load(p)
    assert not r.has_encoders and r.board.name == "arduino-uno"
    assert tomllib.loads(toml_text(r))["board"]["name"] == "arduino-uno"


def test_geometry_hash_ignores_what_a_table_does_not_depend_on():
    other = replace(DEFAULT, name="mine", goal=replace(DEFAULT.goal, x_mm=1234.0),
                    board=replace(DEFAULT.board, name="arduino-uno", pins={"pwm_left": 3}))
    assert other.geometry_sha == DEFAULT.geometry_sha and other.sha != DEFAULT.sha
    wider = replace(DEFAULT, sensors=replace(DEFAULT.sensors, beam="cone"))
    assert wider.geometry_sha != DEFAULT.geometry_sha
    blue = replace(DEFAULT, board=replace(DEFAULT.board, name="stm32f103"))
    assert blue.geometry_sha == DEFAULT.geometry_sha  # a table runs on any board (its own LUT, its PWM scale)


def test_a_policy_for_another_geometry_is_refused(tmp_path):
    pol = pf.Policy(q=[[0.0] * 4 for _ in range(40)], robot={"sensors": {"beam": "cone"}})
    with pytest.raises(BvqError, match=r"trained for another robot geometry .* \(sensors.beam: 'cone' there, 'ray' here\)"):
        robot_for(pol, None)
    p = tmp_path / "r.toml"
    p.write_text('[sensors]\nbeam = "cone"\n[goal]\nx_mm = 2500\n')
    assert robot_for(pol, p).goal.x_mm == 2500


def test_the_wheelbase_is_turned_into_metres_once():
    """The simulator's turn rate, its gear joint and the geometric baselines all read
    ``RobotProfile.wheelbase_m``; no other module divides ``wheelbase_mm`` itself."""
    robot = replace(DEFAULT, drive=replace(DEFAULT.drive, wheelbase_mm=120.0))
    assert robot.wheelbase_m == 0.12
    assert robot_params(World(load_config("static"), robot=robot)).wheelbase_m == 0.12
    pkg = Path(__file__).resolve().parents[2] / "bvq"
    converts = [str(p.relative_to(pkg)) for p in pkg.rglob("*.py")
                if re.search(r"wheelbase_mm\s*/\s*1000|wheelbase_mm\s*\*\s*1e-3", p.read_text())]
    assert converts == ["robot/profile.py"]


def test_an_odometry_calibration_is_the_boards_belief_not_the_geometry(tmp_path):
    """A calibrated [odometry] changes the board's constants and the profile hash, not the geometry
    hash: a policy trained for the uncalibrated robot runs on the calibrated one; an uncalibrated
    profile hashes and prints as before the table existed."""
    path = tmp_path / "cal.toml"
    path.write_text("[odometry]\nwheel_radius_left_mm = 59.5\nwheel_radius_right_mm = 60.7\ntrack_mm = 153.1\n")
    cal = load(path)
    assert cal.geometry_sha == DEFAULT.geometry_sha and cal.sha != DEFAULT.sha
    assert DEFAULT.sha.startswith("c3656dd037a63584") and "[odometry]" not in toml_text(DEFAULT)
    assert load_text(tmp_path, toml_text(cal)) == cal
    policy = pf.load(resolve_policy(None))
    assert robot_for(policy, path) == cal


def test_a_bumper_is_the_boards_belief_and_no_bumper_reads_as_before(tmp_path):
    """A fitted [bumper] changes the odometry's constant and the profile hash, not the geometry: a
    policy trained without it exports with it; a profile without one records, hashes and prints
    as before the table existed."""
    path = tmp_path / "bumper.toml"
    path.write_text("[bumper]\nfitted = true\nodometry_share = 0.3\n")
    b = load(path)
    assert b.geometry_sha == DEFAULT.geometry_sha and b.sha != DEFAULT.sha
    assert odo_params(b, 255).held_q8 == 77 and odo_params(DEFAULT, 255).held_q8 == 256
    assert "bumper" not in to_dict(DEFAULT) and "[bumper]" not in toml_text(DEFAULT)
    assert load_text(tmp_path, toml_text(b)) == b
    assert robot_for(pf.load(resolve_policy(None)), path) == b
    r = CliRunner().invoke(main, ["robot", "check", str(path)])
    assert r.exit_code == 0 and "the odometry keeps 77/256 of each step's distance" in r.output
    unfitted = replace(DEFAULT, bumper=replace(b.bumper, fitted=False))  # a share alone holds nothing
    assert not odo_params(unfitted, 255).holds


def load_text(tmp_path, text: str):
    p = tmp_path / "again.toml"
    p.write_text(text)
    return load(p)


def test_a_single_channels_direction_lag_takes_only_an_8_bit_pwm():
    """The wheel-direction stage keeps quarter duties in an int8 (bvq.pipeline.wheel_dir): a
    wider PWM is refused, not wrapped; an 8-bit one gets the lag of its motor's time constant."""
    robot = replace(DEFAULT, encoders=replace(DEFAULT.encoders, kind="single"))
    assert odo_params(robot, 255).wheel_k == wheel_dir.lag_k(DEFAULT.drive.motor_tau_s) == 46
    assert odo_params(DEFAULT, 255).wheel_k == 0
    with pytest.raises(BvqError, match="PWM of at most 255"):
        odo_params(robot, 1000)
