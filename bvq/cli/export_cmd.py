"""``bvq export``: a policy file -> firmware folder for the Mega, the Blue Pill or any C target."""

from __future__ import annotations

import dataclasses

import click

from bvq import atomic
from bvq.boards import DEFAULT_BOARD, BoardOptions, get_board, names
from bvq.codegen.core import CoreOptions
from bvq.codegen.defaults import resolve_policy
from bvq.codegen.export import DEFAULT_NAME, ExportOptions, export, quantization_report
from bvq.pipeline import policy as pf

_D = get_board(DEFAULT_BOARD).default_options().pins


@click.command("export")
@click.option("--target", type=click.Choice(names()), required=True, help="the board to generate for")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy JSON (default: the shipped bvq/data/default_policy.json)")
@click.option("-o", "--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="output folder (created; replaced only if bvq wrote it, or with --force)")
@click.option("--name", default=DEFAULT_NAME, show_default=True, help="sketch / project name (a C identifier)")
@click.option("--force", is_flag=True, help="replace a non-empty folder bvq did not write")
@click.option("--pwm-left", type=int, help=f"PWM pin, left motor (PWMA/ENA) [board default; Mega {_D['pwm_left']}]")
@click.option("--pwm-right", type=int, help=f"PWM pin, right motor (PWMB/ENB) [board default; Mega {_D['pwm_right']}]")
@click.option("--in-left", type=(int, int), default=None, help="direction pins AIN1 AIN2 (L298N: IN1 IN2) [board default]")
@click.option("--in-right", type=(int, int), default=None, help="direction pins BIN1 BIN2 (L298N: IN3 IN4) [board default]")
@click.option("--stby", type=int, help="TB6612 STBY pin; -1 for none (L298N) [board default]")
@click.option("--track-mm", type=click.IntRange(20, 2000), default=CoreOptions.track_mm, show_default=True,
              help="wheel separation for dead reckoning")
@click.option("--fqbn", default="", help="sketch.yaml default board [the board's own]")
@click.option("--header-target", type=click.Choice(names(lambda b: b.target)), default=DEFAULT_BOARD,
              show_default=True, help="the board whose ADC/PWM a c-header export decides with")
@click.option("--no-telemetry", is_flag=True, help="firmware without serial telemetry/HIL")
def command(target, policy_path, out_dir, name, force, pwm_left, pwm_right, in_left, in_right, stby, track_mm,
            fqbn, header_target, no_telemetry) -> None:
    """Generate firmware from a policy: int8 Q-table, LUT, bvq_decide() and the board code."""
    path = resolve_policy(policy_path)
    atomic.check_folder_output("-o", out_dir, {"--policy": path})
    policy = pf.load(path)
    pins = {k: v for k, v in (("pwm_left", pwm_left), ("pwm_right", pwm_right), ("stby", stby)) if v is not None}
    for side, pair in (("left", in_left), ("right", in_right)):
        if pair is not None:
            pins.update({f"in1_{side}": pair[0], f"in2_{side}": pair[1]})
    opts = ExportOptions(name=name, board=BoardOptions(pins=pins, fqbn=fqbn), core=CoreOptions(track_mm=track_mm),
                         header_target=header_target)
    if no_telemetry:
        opts = dataclasses.replace(opts, telemetry=None)
    out, qz, files = export(policy, target, out_dir, opts, force=force)
    click.echo(f"exported {target} from {path} to {out} ({len(files)} files)")
    click.echo(quantization_report(qz))
