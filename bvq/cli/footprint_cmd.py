"""``bvq verify-footprint``: controller flash/RAM by symbol from the built ELF, 1 kB budget."""

from __future__ import annotations

import tempfile
from pathlib import Path

import click

from bvq.boards import DEFAULT_BOARD, names
from bvq.cli.export_cmd import online_options
from bvq.cli.options import robot_option
from bvq.codegen.export import ExportOptions
from bvq.codegen.online import SAVE_EVERY
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import robot_for
from bvq.verify import footprint


@click.command("verify-footprint")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy JSON (default: the shipped one)")
@click.option("--target", type=click.Choice(names(lambda b: b.build)), default=DEFAULT_BOARD, show_default=True,
              help="the board whose firmware is built and measured")
@click.option("--online-learning", is_flag=True,
              help="the online-learning firmware (bvq export --online-learning): the int16 table in RAM counts")
@click.option("--no-trim", is_flag=True, help="with --online-learning: without the wheel trim (export --no-trim)")
@click.option("--frozen-table", is_flag=True, help="with --online-learning: the table frozen (export --frozen-table)")
@click.option("--no-floor", is_flag=True, help="with --online-learning: without the Sharp floor (export --no-floor)")
@click.option("--timing", is_flag=True,
              help="also run the sketch in simavr (AVR boards) for the time budgets: tick, decide (+ update)")
@robot_option
def command(policy_path, target, online_learning, no_trim, frozen_table, no_floor, robot_path, timing) -> None:
    """Build the firmware and read symbol sizes with pyelftools; exit 1 if over budget, under 5 % spare or a table is
    in RAM."""
    if (no_trim or frozen_table or no_floor) and not online_learning:
        raise BvqError("--no-trim, --frozen-table and --no-floor are for --online-learning")
    online = online_options(online_learning, False, SAVE_EVERY, no_trim, frozen_table, no_floor)  # nothing learns: refused
    path = resolve_policy(policy_path)
    policy = pf.load(path)
    robot = robot_for(policy, robot_path, str(path), board=target)  # a calibrated one: its second LUT counts
    opts = ExportOptions(robot=robot, online=online)
    fp = footprint.measure(policy, target, opts=opts)
    if timing:
        with tempfile.TemporaryDirectory(prefix="bvq-fp-time-") as tmp:
            fp.timing = footprint.measure_timing(policy, target, Path(tmp), opts)
    click.echo(footprint.report(fp))
    problems = fp.problems()
    for p in problems:
        click.echo(f"FAIL: {p}", err=True)
    if problems:
        raise SystemExit(1)
