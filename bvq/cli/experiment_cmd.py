"""``bvq experiment``: the paper's experiments (all controllers, scenarios, statistics, figures)."""

from __future__ import annotations

import os
import shlex
import sys

import click

from bvq.experiments import MAX_JOBS


@click.command("experiment")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="experiment plan (TOML) [default: the built-in paper plan, as experiments/paper.toml]")
@click.option("-o", "--output", default="results", show_default=True, type=click.Path(file_okay=False),
              help="output folder (its cache/ subfolder makes a rerun resume)")
@click.option("--quick", is_flag=True, help="smoke run: the plan's [quick] overrides (a few trials, short training)")
@click.option("-j", "--jobs", type=click.IntRange(1, MAX_JOBS), default=None,
              help=f"worker processes, at most {MAX_JOBS} [default: all cores]")
@click.option("--no-progress", is_flag=True, help="no progress bar")
def command(config_path, output, quick, jobs, no_progress):
    """Run every controller in every scenario (resumable, in parallel) and write report.md, CSVs, figures."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from bvq import atomic
    from bvq.experiments.config import load_plan
    from bvq.experiments.experiment import run_experiment

    atomic.check_folder_output("-o", output, {"--config": config_path})
    plan = load_plan(config_path, quick=quick)
    cmd = "bvq experiment " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if len(sys.argv) > 1 else "bvq experiment"
    console = Console(stderr=True)
    if no_progress:
        info = run_experiment(plan, output, workers=jobs, command=cmd)
    else:
        with Progress(TextColumn("[bold]experiment"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                      TimeRemainingColumn(), console=console) as bar:
            task = bar.add_task("run", total=None)

            def on_progress(done, total):
                bar.update(task, completed=done, total=total)

            info = run_experiment(plan, output, workers=jobs, on_progress=on_progress, command=cmd)
    click.echo(f"{info['jobs']} trials planned: {info['ran']} jobs run, {info['cached']} from the cache, "
               f"{info['elapsed_s']:.0f} s; report: {os.path.join(output, 'report.md')}")
