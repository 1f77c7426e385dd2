"""``bvq calibrate --odometry``: each wheel's radius and the track, fitted from UMBmark's runs
(bvq/robot/umbmark.py), written into the profile's ``[odometry]`` table.

The runs come from the simulator playing a unit with known errors (``--sim-unit SEED``: the
board's odometry drives the squares, the measured ends carry ``--error-mm``), or from a real
robot (``--runs FILE``: a CSV of ``kind,log,x_mm,y_mm`` rows, each ``log`` a ``bvq monitor
--csv`` file of one run and ``x_mm, y_mm`` where the robot truly stopped, measured from its
start mark). The profile is written only when the fit passes, atomically, its other lines kept.
"""

from __future__ import annotations

import csv
import functools
import re
from pathlib import Path

import click

from bvq import atomic
from bvq.boards import target_of
from bvq.errors import BvqError
from bvq.robot import load, umbmark
from bvq.robot.umbmark import Measured, increments

#: the odometry mode's options, added to ``bvq calibrate`` by :func:`odometry_mode`
OPTIONS = [
    click.option("--odometry", is_flag=True, help="calibrate the odometry instead: each wheel's radius and the "
                 "track from UMBmark's squares (docs/robot.md, \"Calibrating the odometry\")"),
    click.option("--sim-unit", type=click.IntRange(0), default=None, metavar="SEED",
                 help="--odometry: the simulator plays unit SEED of the spread's testing range (bvq.sim.units)"),
    click.option("--runs", "runs_path", type=click.Path(exists=True, dir_okay=False),
                 help="--odometry: a real robot's runs, CSV rows kind,log,x_mm,y_mm (kind ccw, cw or straight)"),
    click.option("--side-mm", type=click.FloatRange(300, 10_000), default=2000.0, show_default=True,
                 help="--odometry --sim-unit: the square's side and the straight run's length"),
    click.option("--each", type=click.IntRange(1, 50), default=5, show_default=True,
                 help="--odometry --sim-unit: squares each way"),
    click.option("--error-mm", type=click.FloatRange(0, 100), default=5.0, show_default=True,
                 help="--odometry --sim-unit: the measurements' error (uniform within +-, per axis)"),
]
NAMES = ("odometry", "sim_unit", "runs_path", "side_mm", "each", "error_mm")


def odometry_mode(f):
    """Adds the odometry mode's options to a ``calibrate`` command function: with ``--odometry``
    the mode runs here (with the shared --robot and -o), otherwise ``f`` runs without them."""
    @functools.wraps(f)
    def wrapper(**kw):
        mine = {k: kw.pop(k) for k in NAMES}
        if not mine.pop("odometry"):
            if any(v is not None for k, v in mine.items() if k in ("sim_unit", "runs_path")):
                raise BvqError("--sim-unit and --runs are for --odometry")
            return f(**kw)
        return run(kw["robot_path"], kw["output"], **mine)

    for opt in reversed(OPTIONS):
        wrapper = opt(wrapper)
    return wrapper


def run(robot_path, output, sim_unit, runs_path, side_mm, each, error_mm) -> None:
    """Fit, report, write the profile (or nothing)."""
    out = output or robot_path
    if out is None:
        raise BvqError("give -o PROFILE (the shipped robot, calibrated, goes there), or --robot FILE to update")
    if (sim_unit is None) == (runs_path is None):
        raise BvqError("--odometry: give --sim-unit SEED (the simulator plays a unit) or --runs FILE (a real robot's runs)")
    atomic.check_outputs({"-o": out}, {"--runs": runs_path})
    robot = load(robot_path)
    pwm_max = target_of(robot.board.name).pwm_max
    truth = None
    if sim_unit is not None:
        runs, truth = _simulated(robot, sim_unit, side_mm, each, error_mm)
    else:
        runs = read_runs(runs_path, robot.has_encoders)
    got = umbmark.fit(runs, umbmark.believed(robot, pwm_max))
    cal = umbmark.calibrated(robot, got.wheels, pwm_max)
    _report(runs, got, robot, cal, truth)
    text = with_odometry(Path(robot_path).read_text(encoding="utf-8") if robot_path else "", cal.odometry)
    atomic.write_text(out, text)
    click.echo(f"calibrate: wrote {out}; export with `bvq export --robot {out}` (the odometry's calibration is not "
               "in the geometry hash: the policy needs no retraining)")


def _simulated(robot, seed: int, side_mm: float, each: int, error_mm: float):
    """The runs the simulated unit ``seed`` drives, and its true (left, right, track) in mm."""
    from bvq.sim import load_config  # deferred: pymunk, for the simulated mode only
    from bvq.sim.config import apply_overrides
    from bvq.sim.square import Plan, simulated_runs
    from bvq.sim.units import draw

    unit = draw(1, seed, "E")[0]
    click.echo(f"calibrate: the simulator plays unit E{seed}: {unit.describe()}")
    cfg = apply_overrides(load_config("static"), {"reality": unit.reality()})
    runs = simulated_runs(cfg, robot, Plan(side_mm=side_mm, each=each, error_mm=error_mm), seed)
    d = robot.drive
    return runs, (d.wheel_radius_mm * (1 + unit.left.wheel), d.wheel_radius_mm * (1 + unit.right.wheel),
                  d.wheelbase_mm * (1 + unit.track))


def read_runs(path: str, encoders: bool) -> list[Measured]:
    """The runs file: each row's log (its counters, or its duties without encoders) and measured end."""
    base = Path(path).parent
    runs = []
    with open(path, newline="", encoding="utf-8") as fh:
        for i, row in enumerate(csv.DictReader(fh), start=2):
            try:
                kind, log, x, y = row["kind"].strip(), row["log"].strip(), float(row["x_mm"]), float(row["y_mm"])
            except (KeyError, TypeError, ValueError, AttributeError):
                raise BvqError(f"{path}: line {i}: give kind,log,x_mm,y_mm (x_mm and y_mm numbers)") from None
            dl, dr = increments(_log_columns(base / log, encoders, f"{path}: line {i}"), not encoders)
            runs.append(Measured(kind, dl, dr, (x, y)))
    return runs


def _log_columns(log: Path, encoders: bool, where: str) -> list[tuple[int, int]]:
    cols = ("enc_l", "enc_r") if encoders else ("pwm_l", "pwm_r")
    try:
        with open(log, newline="", encoding="utf-8") as fh:
            return [(int(r[cols[0]]), int(r[cols[1]])) for r in csv.DictReader(fh)]
    except OSError as e:
        raise BvqError(f"{where}: cannot read {log}: {e.strerror}") from None
    except (KeyError, TypeError, ValueError):
        raise BvqError(f"{where}: {log} is not a `bvq monitor --csv` log (columns {', '.join(cols)})") from None


def with_odometry(text: str, cal) -> str:
    """``text`` (a profile's TOML) with its ``[odometry]`` table replaced by ``cal``'s (or added)."""
    kept = re.sub(r"(?ms)^\[odometry\]\n.*?(?=^\[|\Z)", "", text).rstrip()
    table = (f"[odometry]\n# bvq calibrate --odometry\nwheel_radius_left_mm = {cal.wheel_radius_left_mm!r}\n"
             f"wheel_radius_right_mm = {cal.wheel_radius_right_mm!r}\ntrack_mm = {cal.track_mm!r}\n")
    return (kept + "\n\n" if kept else "") + table


def _report(runs, got, robot, cal, truth) -> None:
    click.echo("   run       measured end (mm)   off before   off after the fit")
    for k, (r, b, a) in enumerate(zip(runs, got.before_mm, got.residuals_mm)):
        click.echo(f"  {k + 1:2d} {r.kind:8s} {r.end_mm[0]:8.1f} {r.end_mm[1]:8.1f}   {b:8.1f} mm   {a:8.1f} mm")
    left, right, track = robot.odometry_wheels()
    o = cal.odometry
    sl, sr, st = (100 * s for s in got.sigma)
    click.echo(f"calibrate: left wheel {left:g} -> {o.wheel_radius_left_mm:g} mm (+-{sl:.2f} %), right wheel "
               f"{right:g} -> {o.wheel_radius_right_mm:g} mm (+-{sr:.2f} %), track {track:g} -> {o.track_mm:g} mm "
               f"(+-{st:.2f} %)")
    if truth is not None:
        click.echo(f"calibrate: the simulated unit's truth: {truth[0]:.4f} / {truth[1]:.4f} mm, track {truth[2]:.3f} mm")
