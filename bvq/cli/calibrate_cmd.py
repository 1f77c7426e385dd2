"""``bvq calibrate``: measure this robot's own parts and write what was measured into its profile.

The default mode fits each Sharp unit's curve (docs/robot.md, "Calibrating the Sharps"): from a
running board (``--port``) or from measured rows (``--from-csv``). Other modes join here as
flags that switch the mode (``--odometry``); the options shared by every mode come first.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import click

from bvq import atomic
from bvq.boards import target_of
from bvq.cli.calibrate_odometry import odometry_mode
from bvq.cli.options import progress, robot_option
from bvq.errors import BvqError
from bvq.robot import from_dict, load
from bvq.robot.curve_fit import DEFAULT_CM, SIDES, Fit, Point, csv_text, fit_all, read_csv, volts, with_curves


@click.command("calibrate")
@odometry_mode  # --odometry and its options (bvq/cli/calibrate_odometry.py)
# -- shared by every mode
@click.option("--port", "-p", help="serial port of the running board (or of `bvq emulate`)")
@click.option("--baud", "-b", type=click.IntRange(1, 12_000_000), default=115200, show_default=True)
@robot_option
@click.option("-o", "--output", type=click.Path(dir_okay=False),
              help="profile to write [default: --robot itself, updated in place]")
# -- the Sharps (the default mode)
@click.option("--from-csv", "csv_path", type=click.Path(exists=True, dir_okay=False),
              help="fit measured rows (side,cm,adc[,frames]) instead of reading a board")
@click.option("--distances", default=",".join(f"{d:g}" for d in DEFAULT_CM), show_default=True,
              help="target distances to present, cm, comma-separated (at least 4, from 8 cm)")
@click.option("--frames", type=click.IntRange(25, 10_000), default=25, show_default=True,
              help="frames averaged per distance and sensor")
@click.option("--side", type=click.Choice(("both",) + SIDES), default="both", show_default=True,
              help="measure one sensor at a time (then --resume for the other)")
@click.option("--points", "points_path", type=click.Path(dir_okay=False),
              help="where the measured points are kept as they come [OUTPUT with .points.csv]")
@click.option("--resume", is_flag=True, help="continue from --points: measure only what it lacks")
def command(port, baud, robot_path, output, csv_path, distances, frames, side, points_path, resume) -> None:
    """Calibrate the Sharps: present a flat target at each distance, fit each unit's curve,
    write [sensors.left.curve] / [sensors.right.curve] into the profile.

    With --port it prompts for each distance (Enter on stdin when the target is in place) and
    averages the board's raw codes there; the points are saved as they come, so a run that
    stops can --resume. The profile is written only when both fits pass."""
    out = output or robot_path
    if out is None:
        raise BvqError("give -o PROFILE (the shipped robot with its curves goes there), or --robot FILE to update")
    robot = load(robot_path)
    target = target_of(robot.board.name)
    if csv_path:
        if port or resume:
            raise BvqError("--from-csv fits a file: give no --port or --resume")
        atomic.check_outputs({"-o": out}, {"--from-csv": csv_path})
        points = read_csv(csv_path)
    else:
        if not port:
            raise BvqError("give --port (the running board, or `bvq emulate`'s pty) or --from-csv FILE")
        points_path = points_path or str(Path(out).with_suffix(".points.csv"))
        atomic.check_outputs({"-o": out, "--points": points_path})
        points = session(port, baud, _distances(distances), frames, side, Path(points_path), resume)
    fits = fit_all(points, target)
    for f in fits:
        _report(f, target)
    text = with_curves(Path(robot_path).read_text(encoding="utf-8") if robot_path else "", fits)
    from_dict(tomllib.loads(text))  # the board's checks (its ADC range) before anything is written
    atomic.write_text(out, text)
    click.echo(f"calibrate: wrote {out}; export with `bvq export --robot {out}` (a curve is not in the geometry "
               "hash: the policy needs no retraining)")


def _distances(text: str) -> list[float]:
    try:
        cms = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise BvqError(f"--distances {text}: give numbers of cm, comma-separated") from None
    if len(set(cms)) < 4 or cms != sorted(set(cms)) or cms[0] < 8 or cms[-1] > 150:
        raise BvqError(f"--distances {text}: give at least 4 distinct distances, rising, within 8-150 cm")
    return cms


def session(port: str, baud: int, distances: list[float], frames: int, side: str, points_path: Path,
            resume: bool) -> list[Point]:
    """Prompt for each distance, average the board's raw codes there, keep the points as they come."""
    from bvq.telemetry.link import Link  # deferred: pyserial
    from bvq.telemetry.sensors import Silent, read_codes

    if points_path.exists() and not resume:
        raise BvqError(f"--points {points_path}: exists (--resume continues from it; delete it to start again)")
    points = read_csv(points_path) if resume and points_path.exists() else []
    sides = SIDES if side == "both" else (side,)
    have = {(p.side, p.cm) for p in points}
    todo = [cm for cm in distances if any((s, cm) not in have for s in sides)]
    stdin = click.get_text_stream("stdin")
    link = Link(port, baud)
    try:
        for cm in todo:
            click.echo(f"calibrate: put the flat target {cm:g} cm from the {' and '.join(sides)} sensor's face, "
                       "square to its beam; press Enter")
            if not stdin.readline():
                raise BvqError(f"calibrate: no Enter on stdin at {cm:g} cm; {_kept(points, points_path)}")
            try:
                with progress(f"{cm:g} cm") as bar:
                    task = bar.add_task("", total=frames, info="")
                    codes = read_codes(link, frames, lambda n: bar.update(task, completed=n))
            except Silent as e:
                what = f"{port} went silent at {cm:g} cm ({e})" if points else str(e)
                raise BvqError(f"calibrate: {what}; {_kept(points, points_path)}") from None
            for k, s in enumerate(SIDES):
                if s in sides:
                    points.append(Point(s, cm, sum(c[k] for c in codes) / len(codes), len(codes)))
            atomic.write_text(points_path, csv_text(points))
    finally:
        link.close()
    return points


def _kept(points: list[Point], path: Path) -> str:
    """What a stopped session says: where its points are (the profile is untouched)."""
    if not points:
        return "nothing was measured; the profile is untouched"
    return (f"the {len({p.cm for p in points})} distances measured are in {path} (the profile is untouched); "
            "rerun with --resume to measure the rest")


def _report(f: Fit, target) -> None:
    c = f.curve
    click.echo(f"calibrate: {f.side}: V = {c.a:.4g} / (d + {c.b:.4g}) + {c.c:.4g} (d cm, V volts)")
    click.echo("     cm     code  frames  V measured  V fitted  residual  reads back")
    for p, mv, err in zip(f.points, f.mv, f.cm):
        click.echo(f"  {p.cm:5g}  {p.adc:7.1f}  {p.frames:6d}  {volts(target, p.adc):8.3f} V  {c.far(p.cm):6.3f} V  "
                   f"{mv:+6.1f} mV  {p.cm + err:6.2f} cm ({err:+.2f})")
