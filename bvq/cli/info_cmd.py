"""``bvq pipeline``: print the decision pipeline's integer tables for a target."""

from __future__ import annotations

import click

from bvq.pipeline.actions import ACTION_SETS
from bvq.pipeline.encoders import ENCODERS
from bvq.pipeline.spec import build_pipeline
from bvq.pipeline.targets import TARGETS


@click.command("pipeline")
@click.option("--target", type=click.Choice(sorted(TARGETS)), default="arduino-mega", show_default=True)
@click.option("--encoder", type=click.Choice(sorted(ENCODERS)), default="paper", show_default=True)
@click.option("--actions", type=click.Choice(sorted(ACTION_SETS)), default="paper", show_default=True)
def command(target: str, encoder: str, actions: str) -> None:
    """Show the LUT, bins and duty table the robot decides with."""
    p = build_pipeline(encoder, actions, None, target)
    click.echo(f"target {p.target.name}: {p.target.adc_bits}-bit ADC at {p.target.vref_mv} mV, PWM 0..{p.target.pwm_max}")
    click.echo(f"encoder {encoder}: {p.n_states} states; {p.encoder.doc}")
    for f in p.encoder.features:
        click.echo(f"  {f.kind:8s} size {f.size}" + (f" edges {list(f.edges)} mm" if f.edges else ""))
    click.echo(f"actions {actions}: " + ", ".join(
        f"{a.name}=({l},{r})" for a, (l, r) in zip(p.actions.actions, p.duties)))
    click.echo(f"LUT (ADC>>{p.lut_shift} -> mm): {list(p.lut)}")
