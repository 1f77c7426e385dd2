"""``bvq energy``: the power model's numbers, energy per episode by controller and scenario, and
the energy-aware variant against the plain one. ``docs/energy.md`` quotes these commands."""

from __future__ import annotations

import json
import sys

import click

from bvq import atomic
from bvq.errors import BvqError
from bvq.experiments import MAX_JOBS
from bvq.experiments.registry import LABELS, NEEDS_POLICY
from bvq.learn.layouts import EVAL_STRIDE
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import DEFAULT_POLICY

#: every registered controller but the float table: energy is measured on what a robot runs (int8)
ALL_CONTROLLERS = tuple(n for n in LABELS if n != "qbv_float")
SCENARIOS = ("static", "dynamic", "noisy")


@click.group("energy")
def command() -> None:
    """Electrical energy: motor/driver/electronics model, per-episode energy, battery life."""


@command.command("params")
def params_cmd() -> None:
    """Print the power model's parts, derived constants and reference operating points."""
    from bvq.sim.power import DEFAULT_MODEL as m  # deferred: pymunk (bvq.sim); `bvq --help` loads none of it
    from bvq.sim.power import PAPER_BATTERY_LIFE_H

    for k, v in m.describe().items():
        click.echo(f"{k:24s} {v:.4g}" if isinstance(v, float) else f"{k:24s} {v}")
    click.echo("operating points (battery power W, armature current A per motor):")
    for label, d, om in (("idle", 0.0, 0.0), ("cruise forward 0.8", 0.8, 4.0), ("cruise full 1.0", 1.0, 5.0),
                         ("stalled at 0.8", 0.8, 0.0), ("stalled at 1.0", 1.0, 0.0)):
        p, i = m.power(d, d, om, om)
        click.echo(f"  {label:20s} {p:6.3f} W  {i:6.3f} A  battery life {m.battery_life_h(p):5.1f} h")
    need = m.battery.usable_wh / PAPER_BATTERY_LIFE_H
    click.echo(f"the paper's ~{PAPER_BATTERY_LIFE_H:g} h needs a mean of {need:.2f} W from this pack "
               f"({m.battery.capacity_ah * m.battery.v_nominal / PAPER_BATTERY_LIFE_H:.2f} W using 100 %)")


def _argv() -> list[str]:
    args = sys.argv[1:]
    return args[args.index("report") + 1:] if "report" in args else args


def _names(text: str, what: str) -> list[str]:
    """A comma-separated option as a list; an empty one is an error, not an empty report."""
    out = [s.strip() for s in text.split(",") if s.strip()]
    if not out:
        raise BvqError(f"no {what} given")
    return out


@command.command("report")
@click.option("--controllers", default=",".join(ALL_CONTROLLERS), show_default=True)
@click.option("--scenarios", default=",".join(SCENARIOS), show_default=True)
@click.option("--trials", type=click.IntRange(2, EVAL_STRIDE), default=30, show_default=True)
@click.option("--seed", "eval_seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="evaluation seed (unseen layouts, as bvq evaluate)")
@click.option("--policy", "policy_paths", type=click.Path(dir_okay=False, exists=True), multiple=True,
              help="policy file for the Q-BV controllers; repeat for one Q-BV per policy "
                   "[default: the packaged default policy]")
@click.option("--jobs", type=click.IntRange(1, MAX_JOBS), default=1, show_default=True, help="worker processes")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None, help="write the bar chart PNG")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None)
def report_cmd(controllers, scenarios, trials, eval_seed, policy_paths, jobs, plot_path, json_path):
    """Energy per episode, mean/peak power, peak current and battery life, by controller and scenario."""
    from bvq.experiments import energy, figures  # deferred: pymunk and scipy, as above
    from bvq.sim.power import DEFAULT_MODEL, PAPER_BATTERY_LIFE_H

    ctrls = _names(controllers, "controllers")
    scens = _names(scenarios, "scenarios")
    atomic.check_outputs({"--json": json_path, "--plot": plot_path},
                         {f"--policy {p}": p for p in policy_paths})
    atomic.check_suffix("--plot", plot_path, ".png")
    policies = list(policy_paths)
    if any(c in NEEDS_POLICY for c in ctrls) and not policies:
        if not DEFAULT_POLICY.is_file():
            raise BvqError("qbv controllers need --policy (no packaged default policy found)")
        policies = [str(DEFAULT_POLICY)]
    labels, table = energy.report_cells(ctrls, scens, policies, trials, eval_seed, jobs)
    click.echo(f"{trials} unseen layouts per cell (evaluation seed {eval_seed}); policies {', '.join(policies) or '-'}")
    click.echo(f"{'controller':28s} {'scenario':8s} {'energy J':>18s} {'motor J':>7s} {'J/m':>6s} {'mean W':>7s} "
               f"{'peak W':>7s} {'peak A':>7s} {'hi-load':>7s} {'life h':>7s} {'succ':>5s} {'coll':>5s}")
    for r in table:
        e = r["energy_j"]
        click.echo(f"{r['controller']:28s} {r['scenario']:8s} {e[0]:7.1f} [{e[1]:5.1f},{e[2]:5.1f}] "
                   f"{r['motor_energy_j']:7.2f} {r['j_per_m']:6.2f} {r['mean_power_w']:7.3f} {r['peak_power_w']:7.3f} "
                   f"{r['peak_current_a']:7.3f} {r['high_load_s']:6.2f}s {r['battery_life_h']:7.1f} "
                   f"{100 * r['success_rate']:4.0f}% {r['collisions']:5.2f}")
    click.echo(f"battery life: {DEFAULT_MODEL.battery.name}, {DEFAULT_MODEL.battery.usable_wh:.2f} Wh usable, "
               f"at the cell's mean power; paper: ~{PAPER_BATTERY_LIFE_H:g} h")
    files: dict = {}
    if json_path:
        files[json_path] = json.dumps({"trials": trials, "seed": eval_seed, "policies": policies, "cells": table},
                                      indent=1) + "\n"
    if plot_path:
        caption = (f"bvq energy report {' '.join(_argv())}   "
                   f"({trials} unseen layouts per bar, evaluation seed {eval_seed})")
        files[plot_path] = figures.energy_png(table, scens, labels, caption)
    atomic.write_all(files)
    if plot_path:
        click.echo(f"wrote {plot_path}")


@command.command("compare")
@click.option("--a", "pol_a", type=click.Path(dir_okay=False, exists=True), required=True,
              help="policy file (e.g. the energy variant)")
@click.option("--b", "pol_b", type=click.Path(dir_okay=False, exists=True), required=True,
              help="policy file to compare against (e.g. the paper variant)")
@click.option("--scenarios", default="static", show_default=True)
@click.option("--trials", type=click.IntRange(2, EVAL_STRIDE), default=100, show_default=True)
@click.option("--seed", "eval_seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--quantized/--float", default=True, show_default=True, help="decide with the int8 table")
@click.option("--jobs", type=click.IntRange(1, MAX_JOBS), default=1, show_default=True, help="worker processes")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None)
def compare_cmd(pol_a, pol_b, scenarios, trials, eval_seed, quantized, jobs, json_path):
    """Two policies on the same unseen layouts: Welch t-tests on collisions, success, path, energy."""
    from bvq.experiments import energy  # deferred: pymunk and scipy, as above
    from bvq.stats import format_p

    scens = _names(scenarios, "scenarios")
    atomic.check_outputs({"--json": json_path}, {"--a": pol_a, "--b": pol_b})
    va, vb = pf.load(pol_a).variant, pf.load(pol_b).variant
    pairs = energy.compare_policies(pol_a, pol_b, scens, trials, eval_seed, quantized, jobs)
    for sc, pair in pairs.items():
        click.echo(f"scenario {sc}: A = {va} ({pol_a}), B = {vb} ({pol_b}), {trials} paired unseen layouts")
        for key, w in pair.tests.items():
            click.echo(f"  {energy.COMPARED[key]:20s} A {w.mean_a:8.3f}  B {w.mean_b:8.3f}  "
                       f"t({w.df:.1f}) = {w.t:.2f}, p = {format_p(w.p)}")
        for tag, jm in zip("AB", pair.j_per_m):  # energy per metre, the efficiency the paper's claim is about
            click.echo(f"  {tag}: {jm:.2f} J/m pooled")
    if json_path:
        tests = {sc: {k: {"mean_a": w.mean_a, "mean_b": w.mean_b, "t": w.t, "df": w.df, "p": w.p,
                          "hedges_g": w.hedges_g} for k, w in pair.tests.items()} for sc, pair in pairs.items()}
        atomic.write_text(json_path, json.dumps({"a": pol_a, "b": pol_b, "trials": trials, "seed": eval_seed,
                                                 "quantized": quantized, "tests": tests}, indent=1) + "\n")
