"""``bvq export``: a policy file -> firmware folder for the Mega, the Blue Pill or any C target."""

from __future__ import annotations

import dataclasses

import click

from bvq import atomic
from bvq.codegen import mega
from bvq.codegen.core import CoreOptions
from bvq.codegen.defaults import resolve_policy
from bvq.codegen.export import DEFAULT_FQBN, DEFAULT_NAME, EXPORT_TARGETS, ExportOptions, export, quantization_report
from bvq.pipeline import policy as pf
from bvq.pipeline.targets import TARGETS

_D = mega.MotorPins()


@click.command("export")
@click.option("--target", type=click.Choice(EXPORT_TARGETS), required=True, help="what to generate")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy JSON (default: the shipped bvq/data/default_policy.json)")
@click.option("-o", "--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="output folder (created; replaced only if bvq wrote it, or with --force)")
@click.option("--name", default=DEFAULT_NAME, show_default=True, help="sketch / project name (a C identifier)")
@click.option("--force", is_flag=True, help="replace a non-empty folder bvq did not write")
@click.option("--pwm-left", type=int, default=_D.pwm_left, show_default=True, help="Mega PWM pin, left motor (PWMA/ENA)")
@click.option("--pwm-right", type=int, default=_D.pwm_right, show_default=True, help="Mega PWM pin, right motor (PWMB/ENB)")
@click.option("--in-left", type=(int, int), default=(_D.in1_left, _D.in2_left), show_default=True,
              help="Mega direction pins AIN1 AIN2 (L298N: IN1 IN2)")
@click.option("--in-right", type=(int, int), default=(_D.in1_right, _D.in2_right), show_default=True,
              help="Mega direction pins BIN1 BIN2 (L298N: IN3 IN4)")
@click.option("--stby", type=int, default=_D.stby, show_default=True, help="TB6612 STBY pin; -1 for none (L298N)")
@click.option("--track-mm", type=click.IntRange(20, 2000), default=CoreOptions.track_mm, show_default=True,
              help="wheel separation for dead reckoning")
@click.option("--fqbn", default=DEFAULT_FQBN, show_default=True, help="sketch.yaml default board")
@click.option("--header-target", type=click.Choice(sorted(TARGETS)), default="arduino-mega", show_default=True,
              help="ADC/PWM resolution of a c-header export")
@click.option("--no-telemetry", is_flag=True, help="Mega sketch without Serial telemetry/HIL")
def command(target, policy_path, out_dir, name, force, pwm_left, pwm_right, in_left, in_right, stby, track_mm,
            fqbn, header_target, no_telemetry) -> None:
    """Generate firmware from a policy: int8 Q-table, LUT, bvq_decide() and the board code."""
    path = resolve_policy(policy_path)
    atomic.check_folder_output("-o", out_dir, {"--policy": path})
    policy = pf.load(path)
    pins = mega.MotorPins(pwm_left, pwm_right, in_left[0], in_left[1], in_right[0], in_right[1], stby)
    opts = ExportOptions(name=name, pins=pins, core=CoreOptions(track_mm=track_mm), fqbn=fqbn,
                         header_target=header_target)
    if no_telemetry:
        opts = dataclasses.replace(opts, telemetry=None)
    out, qz, files = export(policy, target, out_dir, opts, force=force)
    click.echo(f"exported {target} from {path} to {out} ({len(files)} files)")
    click.echo(quantization_report(qz))
