"""``bvq monitor``: watch a robot's telemetry live, log it to CSV, or plot a recorded log."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import click

from bvq import atomic
from bvq.codegen.export import policy_sha
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.actions import ACTION_SETS, get_action_set
from bvq.pipeline.defaults import resolve_policy


@click.command("monitor")
@click.option("--port", "-p", help="serial port, e.g. /dev/ttyACM0 (Mega), /dev/ttyUSB0 (USB-serial on STM32 USART1)")
@click.option("--baud", "-b", type=click.IntRange(1, 12_000_000), default=115200, show_default=True)
@click.option("--csv", "csv_path", type=click.Path(dir_okay=False), help="log every telemetry frame to this CSV")
@click.option("--duration", "-d", type=float, help="stop after this many seconds (default: until Ctrl-C)")
@click.option("--frames", "max_frames", type=click.IntRange(min=1), help="stop after this many telemetry frames")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False),
              help="the policy the board runs, for naming its actions [default: the shipped one]; a board "
                   "that announces another policy is shown with numbered actions")
@click.option("--actions", "action_set", type=click.Choice(sorted(ACTION_SETS)),
              help="name the actions by this action set whatever the board announces [the policy's]")
@click.option("--live/--no-live", default=None, help="rich live view (default: when stdout is a terminal)")
@click.option("--screenshot", type=click.Path(dir_okay=False), help="save the final screen as .svg, .txt or .html")
@click.option("--replay", type=click.Path(exists=True, dir_okay=False), help="plot a CSV log instead of reading a port")
@click.option("--output", "-o", type=click.Path(dir_okay=False), help="PNG for --replay")
def command(port, baud, csv_path, duration, max_frames, policy_path, action_set, live, screenshot, replay, output):
    """Show what a running robot decides: state, action, rates, histograms, link errors."""
    names, known = _names(policy_path, action_set)
    if replay:
        if port:
            raise BvqError("--replay reads a log; do not also give --port")
        from bvq.telemetry.replay import plot_timeline  # deferred: matplotlib

        out = str(Path(replay).with_suffix(".png")) if output is None else output
        atomic.check_outputs({"-o": out}, {"--replay": replay, "--policy": policy_path})
        atomic.check_suffix("-o", out, ".png")
        n = plot_timeline(replay, out, names)
        click.echo(f"monitor: plotted {n} frames from {replay} to {out}")
        return
    if not port:
        raise BvqError("give --port (or --replay LOG.csv)")
    if output:
        raise BvqError("-o is the PNG of --replay; a live run logs with --csv")
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise BvqError(f"--duration {duration}: give a positive number of seconds")
    atomic.check_outputs({"--csv": csv_path, "--screenshot": screenshot}, {"--policy": policy_path})
    from bvq.telemetry.monitor import SCREEN_FORMATS, watch  # deferred: rich and pyserial

    if screenshot and Path(screenshot).suffix.lower() not in SCREEN_FORMATS:
        raise BvqError(f"--screenshot {screenshot}: name it *.svg, *.html or *.txt")
    watch(port, baud, csv_path, duration, max_frames, names, sys.stdout.isatty() if live is None else live,
          screenshot, click.echo, known)


def _names(policy_path: str | None, action_set: str | None) -> tuple[list[str], dict[int, list[str]] | None]:
    """The action names to start with, and the names by policy id that the board's ``hello``
    picks from (None: ``--actions`` fixed them)."""
    if action_set:
        if policy_path:
            raise BvqError("--actions names the actions itself; give it or --policy, not both")
        return [a.name for a in ACTION_SETS[action_set].actions], None

    p = pf.load(resolve_policy(policy_path))
    names = [a.name for a in get_action_set(p.actions).actions]
    return names, {int(policy_sha(p)[:8], 16): names}
