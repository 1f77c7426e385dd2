"""Options and pieces several commands share: ``--robot``, the progress bar."""

from __future__ import annotations

import click

#: ``--robot FILE``: the robot profile a command runs (default: the shipped robot)
robot_option = click.option(
    "--robot", "robot_path", type=click.Path(dir_okay=False), default=None,
    help="robot profile (robot.toml, `bvq robot init` writes one) [default: the shipped robot]")


def progress(label: str):
    """A rich progress bar on stderr with a free ``info`` field."""
    from rich.console import Console  # deferred: rich loads only when a bar is drawn
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    return Progress(
        TextColumn(f"[bold]{label}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[info]}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=False,
    )
