"""``bvq robot``: write the default robot profile, or check one and show what it implies."""

from __future__ import annotations

from pathlib import Path

import click

from bvq import atomic
from bvq.boards import get_board, target_of
from bvq.errors import BvqError
from bvq.robot import envelope, load, toml_text
from bvq.robot.profile import odo_params


@click.group("robot")
def command() -> None:
    """The robot profile (robot.toml): one description of your robot that train, evaluate,
    export, hil and experiment all read (--robot FILE)."""


@command.command("init")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="robot.toml to write")
@click.option("--force", is_flag=True, help="replace an existing file")
def init(output, force) -> None:
    """Write the shipped robot's profile, every field commented."""
    atomic.check_outputs({"-o": output})
    if Path(output).exists() and not force:
        raise BvqError(f"-o {output}: exists (use --force to replace it)")
    atomic.write_text(output, toml_text())
    click.echo(f"wrote {output}: the shipped robot; edit it and run `bvq robot check {output}`")


@command.command("check")
@click.argument("profile", type=click.Path(dir_okay=False))
def check(profile) -> None:
    """Validate a profile and print it with the numbers the firmware derives from it."""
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
    if odo.per_wheel:
        left, right, track = p.odometry_wheels()
        click.echo(f"# calibrated odometry: wheels {left:g} / {right:g} mm, track {track:g} mm; the right wheel's "
                   f"k_d {odo.k_dr}, k_t {odo.k_tr}")
    if odo.holds:
        click.echo(f"# bumper: while bit 0 of bvq_hook_flags() is set the odometry keeps {odo.held_q8}/256 of each "
                   "step's distance (all of its turn)")
    click.echo(f"# by its own estimate the board stops within {p.goal.stop_mm:g} mm of the goal, or at its closest "
               f"approach inside {p.goal.radius_mm:g} mm; a stop farther than {p.goal.radius_mm:g} mm is a failure")
    pins = {**board.pin_defaults(p.encoders.kind), **p.board.pins}
    if pins:
        click.echo("# pins: " + ", ".join(f"{k} {v}" for k, v in pins.items()))
    _where(p)


def _where(p) -> None:
    """Inside the envelope: the nearest envelope profile; outside: a warning per field (the
    profile still trains: the envelope is where bvq's figures were measured, not a limit)."""
    away = envelope.outside(p)
    for line in away:
        click.echo(f"bvq: warning: {line}", err=True)
    near = envelope.nearest(p, envelope.design())
    where = "outside the envelope" if away else "inside the envelope"
    click.echo(f"# {where} of docs/robot.md; the nearest envelope profile is {near.name} "
               f"(experiments/robots/{near.name}.toml, its figures in docs/robot.md)")


@command.command("envelope")
@click.option("-o", "--output", required=True, type=click.Path(file_okay=False),
              help="folder to write the envelope's profiles into (one TOML each)")
def envelope_cmd(output) -> None:
    """Write the envelope's robots (its corners and a seeded sample of its inside,
    docs/robot.md): the profiles bvq's controllers are measured on."""
    profiles = envelope.design()
    folder = Path(output)
    folder.mkdir(parents=True, exist_ok=True)
    for q in profiles:
        atomic.write_text(folder / f"{q.name}.toml", toml_text(q))
    click.echo(f"wrote {len(profiles)} profiles into {output}")
