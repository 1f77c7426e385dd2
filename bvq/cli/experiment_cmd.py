"""``bvq experiment``: the paper's experiments (all controllers, scenarios, statistics, figures)."""

from __future__ import annotations

import os
import shlex
import sys
import tomllib

import click

from bvq import atomic
from bvq.errors import BvqError
from bvq.experiments import MAX_JOBS

#: options that say where the jobs run, not what they compute: left out of the figures' titles,
#: so a cluster run's figures are byte for byte the local run's
_WHERE_OPTIONS = ("--scheduler", "--scheduler-timeout")


def recorded_command(args: list[str]) -> str:
    """The command line the figures print, as typed but without :data:`_WHERE_OPTIONS`."""
    kept: list[str] = []
    skip = False
    for a in args:
        if skip:
            skip = False
        elif a in _WHERE_OPTIONS:
            skip = True  # its value follows
        elif a.split("=", 1)[0] not in _WHERE_OPTIONS:
            kept.append(a)
    return "bvq experiment " + " ".join(shlex.quote(a) for a in kept)


def parse_setting(text: str) -> tuple[str, object]:
    """``KEY=VALUE`` of ``--set``, its value read as TOML (a bare word is a string)."""
    key, eq, value = text.partition("=")
    key = key.strip()
    if not eq or not key or any(not part.strip() for part in key.split(".")):
        raise BvqError(f"--set {text!r}: expected KEY=VALUE, e.g. --set seeds=3")
    try:
        return key, tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        if value.strip() and all(c.isalnum() or c in "-_." for c in value.strip()):
            return key, value.strip()
        raise BvqError(f"--set {key}: {value!r} is not a TOML value (strings in quotes, lists in [ ])") from None


@click.command("experiment")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="experiment plan (TOML) [default: the built-in paper plan, as experiments/paper.toml]")
@click.option("-o", "--output", default="results", show_default=True, type=click.Path(file_okay=False),
              help="output folder (its cache/ subfolder makes a rerun resume)")
@click.option("--quick", is_flag=True, help="smoke run: the plan's [quick] overrides (a few trials, short training)")
@click.option("-j", "--jobs", type=click.IntRange(1, MAX_JOBS), default=None,
              help=f"worker processes, at most {MAX_JOBS} [default: all cores]")
@click.option("--scheduler", metavar="tcp://HOST:PORT", default=None,
              help="run the jobs on this Dask cluster (`dask scheduler`, `dask worker`) instead of local processes")
@click.option("--scheduler-timeout", type=click.FloatRange(0, min_open=True), default=10.0, show_default=True,
              help="seconds to wait for the scheduler to answer, then as long for its first worker")
@click.option("--set", "settings", metavar="KEY=VALUE", multiple=True,
              help="a plan setting over the file's, VALUE in TOML (seeds=3, trials=100, 'only=[\"inside-07\"]', "
                   "quick.trials=2); repeatable")
@click.option("--no-progress", is_flag=True, help="no progress bar")
def command(config_path, output, quick, jobs, scheduler, scheduler_timeout, settings, no_progress):
    """Run every controller in every scenario (resumable, in parallel) and write report.md, CSVs, figures."""
    from rich.console import Console  # deferred with the rest: rich, pymunk, scipy; `bvq --help` loads none
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from bvq.experiments.config import load_plan
    from bvq.experiments.experiment import run_experiment

    if scheduler is not None and jobs is not None:
        raise BvqError("--scheduler runs the jobs on the cluster's workers; leave out --jobs (local processes)")
    atomic.check_folder_output("-o", output, {"--config": config_path})
    plan = load_plan(config_path, quick=quick, settings=dict(map(parse_setting, settings)))
    cmd = recorded_command(sys.argv[2:]) if len(sys.argv) > 1 else "bvq experiment"
    where = {"workers": jobs, "scheduler": scheduler, "scheduler_timeout": scheduler_timeout}
    console = Console(stderr=True)
    if no_progress:
        info = run_experiment(plan, output, command=cmd, **where)
    else:
        bar = Progress(TextColumn("[bold]experiment"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                       TimeRemainingColumn(), console=console)
        task = bar.add_task("run", total=None)

        def on_progress(done, total):
            bar.start()  # at the first report: a run that fails its checks (plan, cluster) shows no bar
            bar.update(task, completed=done, total=total)

        try:
            info = run_experiment(plan, output, on_progress=on_progress, command=cmd, **where)
        finally:
            bar.stop()
    click.echo(f"{info['jobs']} trials planned: {info['ran']} jobs run, {info['cached']} from the cache, "
               f"{info['elapsed_s']:.0f} s; report: {os.path.join(output, 'report.md')}")
