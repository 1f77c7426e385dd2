"""``bvq calibrate``: measure this robot's own parts and write what was measured into its profile.

The default mode fits each Sharp unit's curve (docs/robot.md, "Calibrating the Sharps"): from a
running board (``--port``) or from measured rows (``--from-csv``). Other modes join here as
flags that switch the mode (``--odometry``); the options shared by every mode come first.
"""

from __future__ import annotations

import click

from bvq.cli.calibrate_odometry import odometry_mode
from bvq.cli.options import robot_option
from bvq.errors import BvqError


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
              help="fit measured rows (side,cm,adc) instead of reading a board")
def command(port, baud, robot_path, output, csv_path) -> None:
    """Calibrate the Sharps: present a flat target at each distance, fit each unit's curve,
    write [sensors.left.curve] / [sensors.right.curve] into the profile."""
    raise BvqError("bvq calibrate: not implemented yet")
