"""``bvq pipeline``: print the decision pipeline's integer tables for a board.

By default it is the pipeline of the policy a command would run (``--policy``, or the shipped
one): a default of its own could show a robot nobody flashed. ``--encoder`` and ``--actions``
look at another one.
"""

from __future__ import annotations

import click

from bvq.boards import DEFAULT_BOARD, names, target_of
from bvq.pipeline import policy as pf
from bvq.pipeline.actions import ACTION_SETS
from bvq.pipeline.defaults import resolve_policy
from bvq.pipeline.encoders import ENCODERS
from bvq.pipeline.spec import build_pipeline


@click.command("pipeline")
@click.option("--target", type=click.Choice(names(lambda b: b.target)), default=DEFAULT_BOARD, show_default=True)
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy file whose pipeline to show [default: the shipped one]")
@click.option("--encoder", type=click.Choice(sorted(ENCODERS)), default=None, help="another state encoder [the policy's]")
@click.option("--actions", type=click.Choice(sorted(ACTION_SETS)), default=None, help="another action set [the policy's]")
def command(target: str, policy_path: str | None, encoder: str | None, actions: str | None) -> None:
    """Show the LUT, bins, reflex and duty table the robot decides with."""
    path = resolve_policy(policy_path)
    pol = pf.load(path)
    reflex = pol.reflex if encoder is None and actions is None else None
    p = build_pipeline(encoder or pol.encoder, actions or pol.actions, reflex, target=target_of(target))
    click.echo(f"policy {path} (variant {pol.variant})" + ("" if reflex is pol.reflex else
                                                           "; showing another encoder/action set, no reflex"))
    click.echo(f"target {p.target.name}: {p.target.adc_bits}-bit ADC at {p.target.vref_mv} mV, PWM 0..{p.target.pwm_max}")
    click.echo(f"encoder {p.encoder.name}: {p.n_states} states; {p.encoder.doc}")
    for f in p.encoder.features:
        click.echo(f"  {f.kind:8s} size {f.size}" + (f" edges {list(f.edges)} mm" if f.edges else ""))
    click.echo(f"actions {p.actions.name}: " + ", ".join(
        f"{a.name}=({l},{r})" for a, (l, r) in zip(p.actions.actions, p.duties)))
    if p.reflex_gain_q8:
        click.echo(f"reflex: crossed, {p.reflex.gain:g}/m over {p.reflex_range_mm} mm = gain {p.reflex_gain_q8}/256 "
                   "duty counts per mm of proximity")
    click.echo(f"LUT (ADC>>{p.lut_shift} -> mm): {list(p.lut)}")
