"""``bvq verify-footprint``: controller flash/RAM by symbol from the built ELF, 1 kB budget."""

from __future__ import annotations

import click

from bvq.boards import DEFAULT_BOARD, names
from bvq.pipeline.defaults import resolve_policy
from bvq.pipeline import policy as pf
from bvq.verify import footprint


@click.command("verify-footprint")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy JSON (default: the shipped one)")
@click.option("--target", type=click.Choice(names(lambda b: b.build)), default=DEFAULT_BOARD, show_default=True,
              help="the board whose firmware is built and measured")
def command(policy_path, target) -> None:
    """Build the firmware and read symbol sizes with pyelftools; exit 1 if over budget or a table is in RAM."""
    policy = pf.load(resolve_policy(policy_path))
    fp = footprint.measure(policy, target)
    click.echo(footprint.report(fp))
    problems = fp.problems()
    for p in problems:
        click.echo(f"FAIL: {p}", err=True)
    if problems:
        raise SystemExit(1)
