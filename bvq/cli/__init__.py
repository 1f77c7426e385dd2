"""The ``bvq`` command. Each subcommand lives in its own module here and is registered below."""

from __future__ import annotations

import click

from bvq.cli import (calibrate_cmd, emulate_cmd, energy_cmd, evaluate_cmd, experiment_cmd, export_cmd, flash_cmd,
                     footprint_cmd, hil_cmd, info_cmd, monitor_cmd, pull_cmd, render_cmd, robot_cmd, train_cmd,
                     verify_cmd)
from bvq.errors import BvqError


class _Group(click.Group):
    """Turns a :class:`BvqError` into one line on stderr and exit status 2, never a traceback.

    An ``OSError`` that got past a command's own checks (disk full, a file vanished, a device
    unplugged) is the machine's, not a bug, and gets the same one line."""

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except BvqError as e:
            click.echo(f"bvq: error: {e}", err=True)
            ctx.exit(2)
        except OSError as e:
            where = f"{e.filename}: " if e.filename else ""
            click.echo(f"bvq: error: {where}{e.strerror or e}", err=True)
            ctx.exit(2)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="bvq")
def main() -> None:
    """Train Q-learning Braitenberg vehicles and turn them into verified firmware."""


def _register() -> None:
    """Every command module's ``command``; the list is kept sorted."""
    for mod in (calibrate_cmd, emulate_cmd, energy_cmd, evaluate_cmd, experiment_cmd, export_cmd, flash_cmd, footprint_cmd, hil_cmd, info_cmd, monitor_cmd, pull_cmd, render_cmd, robot_cmd, train_cmd, verify_cmd):
        main.add_command(mod.command)


_register()
