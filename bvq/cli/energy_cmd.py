"""``bvq energy``: the power model's numbers, energy per episode by controller and scenario, and
the energy-aware variant against the plain one. ``docs/energy.md`` quotes these commands."""

from __future__ import annotations

import json
import math
from pathlib import Path

import click

from bvq.errors import BvqError

ALL_CONTROLLERS = ("classical_bv", "qbv_int8", "wall_follow", "potential_fields", "dwa", "astar")
SCENARIOS = ("static", "dynamic", "noisy")
METRICS = ("energy_j", "motor_energy_j", "mean_power_w", "peak_power_w", "peak_current_a", "high_load_s",
           "collisions", "success", "path_length_m", "time_s")


@click.group("energy")
def command() -> None:
    """Electrical energy: motor/driver/electronics model, per-episode energy, battery life."""


@command.command("params")
def params_cmd() -> None:
    """Print the power model's parts, derived constants and reference operating points."""
    from bvq.sim.power import DEFAULT_MODEL as m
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


def _load_policy(path):
    from bvq.pipeline import policy as pf

    return pf.load(path)


def _episode_metrics(controller: str, scenario: str, trial: int, eval_seed: int, policy_path: str | None) -> dict:
    """One seeded episode (process-pool friendly: everything from plain arguments)."""
    from bvq.controllers.episode import run_episode
    from bvq.experiments.registry import NEEDS_POLICY, make_controller
    from bvq.learn import layouts
    from bvq.pipeline.spec import build_pipeline
    from bvq.sim.config import load_config
    from bvq.sim.world import World

    cfg = load_config(scenario)
    policy = _load_policy(policy_path) if controller in NEEDS_POLICY else None
    ctrl = make_controller(controller, policy, cfg.sensor.target)
    pipe = policy.pipeline(cfg.sensor.target) if policy is not None else build_pipeline(target=cfg.sensor.target)
    world = World(cfg, pipeline=pipe)
    seed = layouts.eval_layout(eval_seed, trial)
    r = run_episode(world, ctrl, seed=seed, layout_seed=seed)
    return {k: float(getattr(r, k)) for k in METRICS}


def _run_grid(cells, trials, eval_seed, jobs):
    """cells: list of (label, controller, scenario, policy_path) -> {(label, scenario): [metrics...]}"""
    out = {(lab, sc): [None] * trials for lab, _, sc, _ in cells}
    work = [(lab, c, sc, pol, i) for lab, c, sc, pol in cells for i in range(trials)]
    if jobs <= 1:
        for lab, c, sc, pol, i in work:
            out[(lab, sc)][i] = _episode_metrics(c, sc, i, eval_seed, pol)
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(jobs) as ex:
            futs = {ex.submit(_episode_metrics, c, sc, i, eval_seed, pol): (lab, sc, i) for lab, c, sc, pol, i in work}
            for f, (lab, sc, i) in futs.items():
                out[(lab, sc)][i] = f.result()
    return out


def _mean_ci(xs):
    from bvq.stats import mean_ci95

    return mean_ci95(xs)


def _label(controller: str, policy_path: str | None) -> str:
    from bvq.experiments.registry import LABELS, NEEDS_POLICY

    if controller in NEEDS_POLICY and policy_path:
        return f"{LABELS[controller]}, {_load_policy(policy_path).variant} variant"
    return LABELS[controller]


def _argv() -> list[str]:
    import sys

    args = sys.argv[1:]
    return args[args.index("report") + 1:] if "report" in args else args


@command.command("report")
@click.option("--controllers", default=",".join(ALL_CONTROLLERS), show_default=True)
@click.option("--scenarios", default=",".join(SCENARIOS), show_default=True)
@click.option("--trials", type=click.IntRange(min=2), default=30, show_default=True)
@click.option("--seed", "eval_seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="evaluation seed (unseen layouts, as bvq evaluate)")
@click.option("--policy", "policy_paths", type=click.Path(dir_okay=False, exists=True), multiple=True,
              help="policy file for the Q-BV controllers; repeat for one Q-BV per policy "
                   "[default: the packaged default policy]")
@click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True)
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None, help="write the bar chart PNG")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None)
def report_cmd(controllers, scenarios, trials, eval_seed, policy_paths, jobs, plot_path, json_path):
    """Energy per episode, mean/peak power, peak current and battery life, by controller and scenario."""
    from bvq.codegen.defaults import DEFAULT_POLICY
    from bvq.experiments.registry import LABELS, NEEDS_POLICY
    from bvq.sim.power import DEFAULT_MODEL, PAPER_BATTERY_LIFE_H

    ctrls = [c.strip() for c in controllers.split(",") if c.strip()]
    scens = [s.strip() for s in scenarios.split(",") if s.strip()]
    for c in ctrls:
        if c not in LABELS:
            raise BvqError(f"unknown controller {c!r} (choose from {', '.join(LABELS)})")
    policies = list(policy_paths)
    if any(c in NEEDS_POLICY for c in ctrls) and not policies:
        if not DEFAULT_POLICY.is_file():
            raise BvqError("qbv controllers need --policy (no packaged default policy found)")
        policies = [str(DEFAULT_POLICY)]
    rows_of = [(c, p) for c in ctrls for p in (policies if c in NEEDS_POLICY else [None])]
    labels = [_label(c, p) for c, p in rows_of]
    cells = [(lab, c, s, p) for lab, (c, p) in zip(labels, rows_of) for s in scens]
    res = _run_grid(cells, trials, eval_seed, jobs)
    click.echo(f"{trials} unseen layouts per cell (evaluation seed {eval_seed}); policies {', '.join(policies) or '-'}")
    click.echo(f"{'controller':28s} {'scenario':8s} {'energy J':>18s} {'motor J':>7s} {'J/m':>6s} {'mean W':>7s} "
               f"{'peak W':>7s} {'peak A':>7s} {'hi-load':>7s} {'life h':>7s} {'succ':>5s} {'coll':>5s}")
    table = []
    for lab, _, sc, _ in cells:
        rows = res[(lab, sc)]
        e = _mean_ci([r["energy_j"] for r in rows])
        dist = sum(r["path_length_m"] for r in rows)
        j_per_m = sum(r["energy_j"] for r in rows) / dist if dist > 0 else math.nan
        p_mean = sum(r["energy_j"] for r in rows) / sum(r["time_s"] for r in rows)
        p_peak = max(r["peak_power_w"] for r in rows)
        i_peak = max(r["peak_current_a"] for r in rows)
        life = DEFAULT_MODEL.battery_life_h(p_mean)
        motor_j = sum(r["motor_energy_j"] for r in rows) / len(rows)
        high_s = sum(r["high_load_s"] for r in rows) / len(rows)
        succ = sum(r["success"] for r in rows) / len(rows)
        coll = sum(r["collisions"] for r in rows) / len(rows)
        click.echo(f"{lab:28s} {sc:8s} {e[0]:7.1f} [{e[1]:5.1f},{e[2]:5.1f}] {motor_j:7.2f} {j_per_m:6.2f} "
                   f"{p_mean:7.3f} {p_peak:7.3f} {i_peak:7.3f} {high_s:6.2f}s {life:7.1f} {100 * succ:4.0f}% "
                   f"{coll:5.2f}")
        table.append({"controller": lab, "scenario": sc, "energy_j": list(e), "j_per_m": j_per_m,
                      "mean_power_w": p_mean, "peak_power_w": p_peak, "peak_current_a": i_peak,
                      "motor_energy_j": motor_j, "high_load_s": high_s,
                      "battery_life_h": life, "success_rate": succ, "collisions": coll})
    click.echo(f"battery life: {DEFAULT_MODEL.battery.name}, {DEFAULT_MODEL.battery.usable_wh:.2f} Wh usable, "
               f"at the cell's mean power; paper: ~{PAPER_BATTERY_LIFE_H:g} h")
    if json_path:
        Path(json_path).write_text(json.dumps({"trials": trials, "seed": eval_seed, "policies": policies,
                                               "cells": table}, indent=1) + "\n")
    if plot_path:
        _plot(table, scens, labels, trials, eval_seed, plot_path,
              "bvq energy report " + " ".join(_argv()))
        click.echo(f"wrote {plot_path}")


def _plot(table, scens, labels, trials, eval_seed, path, command_line):
    """Two panels: energy per episode split into electronics and motors; mean power against the
    power the paper's ~6 h would need from this pack."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bvq.sim.power import DEFAULT_MODEL, PAPER_BATTERY_LIFE_H

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.4), dpi=120, gridspec_kw={"width_ratios": [3, 2]})
    w = 0.8 / len(labels)
    by = {(r["controller"], r["scenario"]): r for r in table}
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, lab in enumerate(labels):
        xs = [j + (k - (len(labels) - 1) / 2) * w for j in range(len(scens))]
        rows = [by[(lab, sc)] for sc in scens]
        tot = [r["energy_j"][0] for r in rows]
        mot = [r["motor_energy_j"] for r in rows]
        err = [[r["energy_j"][0] - r["energy_j"][1] for r in rows], [r["energy_j"][2] - r["energy_j"][0] for r in rows]]
        c = colors[k % len(colors)]
        ax.bar(xs, [t - m for t, m in zip(tot, mot)], w, color=c, alpha=0.45)
        ax.bar(xs, mot, w, bottom=[t - m for t, m in zip(tot, mot)], color=c, yerr=err, capsize=2, label=lab)
        bx.bar(xs, [r["mean_power_w"] for r in rows], w, color=c)
    ax.set_xticks(range(len(scens)), scens)
    ax.set_ylabel("electrical energy per episode (J)")
    ax.set_title("Energy per episode (pale: electronics, solid: motors; 95% CI of the total)", fontsize=9)
    ax.legend(fontsize=7, ncol=2, loc="upper right")
    need = DEFAULT_MODEL.battery.usable_wh / PAPER_BATTERY_LIFE_H
    bx.axhline(need, color="k", ls="--", lw=1)
    bx.text(len(scens) - 0.5, need, f"paper's ~{PAPER_BATTERY_LIFE_H:g} h", ha="right", va="bottom", fontsize=7)
    bx.axhline(DEFAULT_MODEL.p_const_w, color="0.5", ls=":", lw=1)
    bx.text(-0.45, DEFAULT_MODEL.p_const_w, "electronics alone", ha="left", va="bottom", fontsize=7,
            color="0.3", bbox={"facecolor": "white", "edgecolor": "none", "pad": 1})
    bx.set_xticks(range(len(scens)), scens)
    bx.set_ylabel("mean electrical power (W)")
    top = max(need, max(r["mean_power_w"] for r in table)) * 1.1
    bx.set_ylim(0.0, top)
    tw = bx.twinx()
    tw.set_ylim(0.0, top)
    hours = [h for h in (4, 5, 6, 8, 10, 12, 16, 24) if DEFAULT_MODEL.battery.usable_wh / h < top]
    tw.set_yticks([DEFAULT_MODEL.battery.usable_wh / h for h in hours], [f"{h} h" for h in hours])
    tw.set_ylabel(f"battery life, {DEFAULT_MODEL.battery.name}, 80% usable", fontsize=8)
    bx.set_title("Mean power and battery life", fontsize=9)
    fig.text(0.01, 0.01, command_line + f"   ({trials} unseen layouts per bar, evaluation seed {eval_seed})",
             fontsize=6, color="0.4")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(path)
    plt.close(fig)


@command.command("compare")
@click.option("--a", "pol_a", type=click.Path(dir_okay=False, exists=True), required=True,
              help="policy file (e.g. the energy variant)")
@click.option("--b", "pol_b", type=click.Path(dir_okay=False, exists=True), required=True,
              help="policy file to compare against (e.g. the paper variant)")
@click.option("--scenarios", default="static", show_default=True)
@click.option("--trials", type=click.IntRange(min=2), default=100, show_default=True)
@click.option("--seed", "eval_seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--quantized/--float", default=True, show_default=True, help="decide with the int8 table")
@click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True)
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None)
def compare_cmd(pol_a, pol_b, scenarios, trials, eval_seed, quantized, jobs, json_path):
    """Two policies on the same unseen layouts: Welch t-tests on collisions, success, path, energy."""
    from bvq.stats import format_p, welch

    ctrl = "qbv_int8" if quantized else "qbv_float"
    scens = [s.strip() for s in scenarios.split(",") if s.strip()]
    va, vb = _load_policy(pol_a).variant, _load_policy(pol_b).variant
    cells = [(f"A:{va}", ctrl, s, pol_a) for s in scens] + [(f"B:{vb}", ctrl, s, pol_b) for s in scens]
    res = _run_grid(cells, trials, eval_seed, jobs)
    out = {}
    for sc in scens:
        a, b = res[(f"A:{va}", sc)], res[(f"B:{vb}", sc)]
        click.echo(f"scenario {sc}: A = {va} ({pol_a}), B = {vb} ({pol_b}), {trials} paired unseen layouts")
        out[sc] = {}
        for key, label in (("collisions", "collisions/episode"), ("success", "success"),
                           ("path_length_m", "path length m"), ("energy_j", "energy J"),
                           ("mean_power_w", "mean power W"), ("peak_power_w", "peak power W"),
                           ("peak_current_a", "peak current A"), ("motor_energy_j", "motor energy J"),
                           ("high_load_s", "high-load time s"), ("time_s", "episode time s")):
            xa, xb = [r[key] for r in a], [r[key] for r in b]
            w = welch(xa, xb)
            click.echo(f"  {label:20s} A {w.mean_a:8.3f}  B {w.mean_b:8.3f}  "
                       f"t({w.df:.1f}) = {w.t:.2f}, p = {format_p(w.p)}")
            out[sc][key] = {"mean_a": w.mean_a, "mean_b": w.mean_b, "t": w.t, "df": w.df, "p": w.p,
                            "hedges_g": w.hedges_g}
        # energy per metre (pooled), the efficiency the paper's claim is about
        for tag, rows in (("A", a), ("B", b)):
            d = sum(r["path_length_m"] for r in rows)
            click.echo(f"  {tag}: {sum(r['energy_j'] for r in rows) / d:.2f} J/m pooled")
    if json_path:
        Path(json_path).write_text(json.dumps({"a": pol_a, "b": pol_b, "trials": trials, "seed": eval_seed,
                                               "quantized": quantized, "tests": out}, indent=1) + "\n")
