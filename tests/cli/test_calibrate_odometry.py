"""``bvq calibrate --odometry``: end to end against the simulator playing a unit with known
errors, from a real robot's runs file, and its refusals (one line, the profile untouched)."""

from __future__ import annotations

import csv

import pytest
from helpers import one_line_error

from bvq.cli import main
from bvq.robot import load
from bvq.sim import load_config
from bvq.sim.config import apply_overrides
from bvq.sim.square import drive
from bvq.sim.units import draw


def test_a_simulated_unit_is_calibrated_into_the_profile_its_other_lines_kept(runner, tmp_path):
    prof = tmp_path / "robot.toml"
    prof.write_text("name = \"mine\"\n\n[goal]\nx_mm = 2500.0\n")
    r = runner.invoke(main, ["calibrate", "--odometry", "--sim-unit", "3", "--robot", str(prof), "--each", "2",
                             "--side-mm", "1500"])
    assert r.exit_code == 0, r.output + r.stderr
    cal = load(prof)
    u = draw(1, 3, "E")[0]
    assert cal.name == "mine" and cal.goal.x_mm == 2500.0
    assert cal.odometry.wheel_radius_left_mm == pytest.approx(60 * (1 + u.left.wheel), rel=3e-3)
    assert cal.odometry.track_mm == pytest.approx(150 * (1 + u.track), rel=3e-3)
    assert "the simulated unit's truth" in r.output and "off after the fit" in r.output
    r = runner.invoke(main, ["calibrate", "--odometry", "--sim-unit", "3", "--robot", str(prof), "--each", "1",
                             "--side-mm", "1500"])  # again: the table is replaced, not repeated
    assert r.exit_code == 0 and prof.read_text().count("[odometry]") == 1


def _runs_file(tmp_path, cfg):
    """A real robot's runs as `bvq monitor --csv` logs (their counters) and the measured ends."""
    rows = []
    for i, kind in enumerate(("ccw", "cw", "straight")):
        run = drive(cfg, load(None), kind, 1500.0)
        log = tmp_path / f"run{i}.csv"
        with open(log, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["host_s", "enc_l", "enc_r"])
            w.writerows([(0.02 * k, a, b) for k, (a, b) in enumerate(run.counts)])
        rows.append(f"{kind},{log.name},{run.true_end_mm[0]:.1f},{run.true_end_mm[1]:.1f}")
    path = tmp_path / "runs.csv"
    path.write_text("kind,log,x_mm,y_mm\n" + "\n".join(rows) + "\n")
    return path


def test_a_real_robots_runs_file_is_fitted(runner, tmp_path):
    cfg = apply_overrides(load_config("static"), {"reality": {"wheel_scale_left": 0.02, "track_scale": -0.03}})
    out = tmp_path / "cal.toml"
    r = runner.invoke(main, ["calibrate", "--odometry", "--runs", str(_runs_file(tmp_path, cfg)), "-o", str(out)])
    assert r.exit_code == 0, r.output + r.stderr
    o = load(out).odometry
    assert o.wheel_radius_left_mm == pytest.approx(61.2, rel=3e-3) and o.track_mm == pytest.approx(145.5, rel=3e-3)


@pytest.mark.parametrize("args, msg", [
    (["--odometry", "-o", "x.toml"], "give --sim-unit SEED"),
    (["--sim-unit", "2", "-o", "x.toml"], "are for --odometry"),
    (["--odometry", "--sim-unit", "2"], "give -o PROFILE"),
])
def test_bad_odometry_calls_are_one_line(runner, tmp_path, args, msg):
    with runner.isolated_filesystem(temp_dir=tmp_path):
        assert msg in one_line_error(runner.invoke(main, ["calibrate", *args]))


def test_a_runs_file_without_a_log_is_one_line_and_writes_nothing(runner, tmp_path):
    runs = tmp_path / "runs.csv"
    runs.write_text("kind,log,x_mm,y_mm\nccw,missing.csv,1,2\n")
    out = tmp_path / "cal.toml"
    msg = one_line_error(runner.invoke(main, ["calibrate", "--odometry", "--runs", str(runs), "-o", str(out)]))
    assert "line 2: cannot read" in msg and not out.exists()
