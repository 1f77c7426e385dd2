"""``bvq robot``: write the default robot profile, or check one and show what it implies."""

from __future__ import annotations

import click


@click.group("robot")
def command() -> None:
    """The robot profile (robot.toml): one description of your robot that train, evaluate,
    export, hil and experiment all read (--robot FILE)."""


@command.command("init")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="robot.toml to write")
@click.option("--force", is_flag=True, help="replace an existing file")
def init(output, force) -> None:
    """Write the shipped robot's profile, every field commented."""
    from pathlib import Path

    from bvq import atomic
    from bvq.errors import BvqError
    from bvq.robot import toml_text

    atomic.check_outputs({"-o": output})
    if Path(output).exists() and not force:
        raise BvqError(f"-o {output}: exists (use --force to replace it)")
    atomic.write_text(output, toml_text())
    click.echo(f"wrote {output}: the shipped robot; edit it and run `bvq robot check {output}`")


@command.command("check")
@click.argument("profile", type=click.Path(dir_okay=False))
def check(profile) -> None:
    """Validate a profile and print it with the numbers the firmware derives from it."""
    from bvq.boards import get_board, target_of
    from bvq.robot import load, toml_text
    from bvq.robot.profile import odo_params

    p = load(profile)
    board = get_board(p.board.name)
    click.echo(toml_text(p).rstrip())
    odo = odo_params(p, target_of(p.board.name).pwm_max)
    click.echo("")
    click.echo(f"# ok: {p.name} on {board.title}; geometry sha256 {p.geometry_sha[:16]}, profile {p.sha[:16]}")
    if p.has_encoders:
        mm = 2 * 3.141592653589793 * p.drive.wheel_radius_mm / p.encoders.counts_per_rev
        click.echo(f"# odometry: {p.encoders.kind} encoders, {mm:.4f} mm per count, k_d {odo.k_d}, k_t {odo.k_t}, "
                   f"clamp +-{odo.dmax} counts per tick")
    else:
        click.echo(f"# odometry: none (open loop from the duties), k_d {odo.k_d}, k_t {odo.k_t}")
    click.echo(f"# by its own estimate the board stops within {p.goal.stop_mm:g} mm of the goal, or at its closest "
               f"approach inside {p.goal.radius_mm:g} mm; a stop farther than {p.goal.radius_mm:g} mm is a failure")
    pins = {**board.pin_defaults(p.encoders.kind), **p.board.pins}
    if pins:
        click.echo("# pins: " + ", ".join(f"{k} {v}" for k, v in pins.items()))
