"""``bvq evaluate``: a policy's Q-BV against the classical BV on the same unseen layouts."""

from __future__ import annotations

import json
from dataclasses import replace

import click

from bvq import atomic
from bvq.boards import target_of
from bvq.cli.options import robot_option
from bvq.learn import layouts
from bvq.learn.layouts import EVAL_STRIDE
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import robot_for


def _fmt_ci(m) -> str:
    return "n/a" if m is None else f"{m[0]:.2f} [{m[1]:.2f}, {m[2]:.2f}]"


@click.command("evaluate")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy file [default: the packaged bvq/data/default_policy.json]")
@click.option("--scenario", default="static", show_default=True, help="static, dynamic or noisy")
@click.option("--trials", type=click.IntRange(2, EVAL_STRIDE), default=100, show_default=True)
@click.option("--quantized", is_flag=True, help="decide with the int8 table (what the robot runs)")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="evaluation seed: picks the block of unseen layouts")
@click.option("--config", "toml", type=click.Path(dir_okay=False), default=None, help="TOML overrides of the scenario")
@robot_option
@click.option("--bearing", type=click.Choice(["odometry", "true"]), default=None,
              help="the controllers' bearing and arrival: the board's odometry, or the truth (analysis) "
                   "[default: the config's, odometry]")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), default=None, help="also write the numbers as JSON")
def command(policy_path, scenario, trials, quantized, seed, toml, robot_path, bearing, json_path):
    """Compare Q-BV and classical BV over seeded layouts never used in training."""
    from rich.console import Console  # deferred with the rest: rich, pymunk, scipy; `bvq --help` loads none
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from bvq.experiments.evaluate import evaluate_policy, load_inputs
    from bvq.sim.world import World
    from bvq.stats import format_p

    path = resolve_policy(policy_path)
    atomic.check_outputs({"--json": json_path}, {"--policy": path, "--config": toml, "--robot": robot_path})
    policy, cfg = load_inputs(path, scenario, toml)
    if bearing is not None:
        cfg = replace(cfg, bearing=bearing)
    robot = robot_for(policy, robot_path, str(path))
    # an impossible maze fails here, in one line
    probe = World(cfg, pipeline=policy.pipeline(target_of(robot.board.name)), robot=robot)
    probe.reset(layouts.eval_layout(seed, 0))
    with Progress(TextColumn("[bold]evaluating"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=Console(stderr=True)) as bar:
        task = bar.add_task("eval", total=trials)
        sums, tests = evaluate_policy(policy, cfg, trials, quantized, seed,
                                      lambda i: bar.update(task, completed=i + 1), robot)
    click.echo(f"policy {path} (variant {policy.variant}), scenario {scenario}, {trials} unseen layouts "
               f"(evaluation seed {seed}); robot {robot.name}, bearing: "
               + ("the board's odometry" if cfg.bearing == "odometry" else "TRUE (analysis; not what the board computes)"))
    for s in sums:
        lo, hi = s.success_ci
        click.echo(
            f"{s.name:16s} success {100 * s.success_rate:5.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]  "
            f"collisions/ep {_fmt_ci(s.collisions)}  path {_fmt_ci(s.path_m)} m  "
            f"time {_fmt_ci(s.time_s)} s  memory {s.memory_bytes} B"
        )
        click.echo(
            f"{'':16s} energy/ep {_fmt_ci(s.energy_j)} J  mean {s.mean_power_w:.3f} W  peak {s.peak_power_w:.2f} W  "
            f"peak motor {s.peak_current_a:.3f} A  battery {s.battery_life_h:.1f} h (paper ~6 h)"
        )
        click.echo(f"{'':16s} odometry error at the end: mean {s.odometry_error_mm[0]:.0f} mm, "
                   f"95th percentile {s.odometry_error_mm[1]:.0f} mm; stops outside the zone "
                   f"{s.stopped_out} ({100 * s.stopped_out / max(1, s.trials):.1f} %)")
    for key, label in (("collisions", "collisions/episode"), ("path_m", "path length"), ("energy_j", "energy/episode"),
                       ("time_s", "completion time")):
        w = tests[key]
        click.echo(f"Welch {label:18s} " + ("n/a (fewer than 2 successes)" if w is None else
                                             f"t({w.df:.1f}) = {w.t:.2f}, p = {format_p(w.p)}"))
    if json_path:
        atomic.write_text(json_path, _json(path, policy, scenario, trials, quantized, seed, cfg.bearing, robot, sums,
                                           tests))


def _json(path, policy, scenario, trials, quantized, seed, bearing, robot, sums, tests) -> str:
    data = {
        "policy": str(path), "variant": policy.variant, "scenario": scenario, "trials": trials,
        "quantized": quantized, "seed": seed, "bearing": bearing, "robot": robot.name,
        "robot_geometry_sha256": robot.geometry_sha,
        "controllers": [
            {"name": s.name, "success_rate": s.success_rate, "success_ci95": list(s.success_ci),
             "collisions": list(s.collisions), "path_m": list(s.path_m),
             "time_s": None if s.time_s is None else list(s.time_s), "memory_bytes": s.memory_bytes,
             "energy_j": list(s.energy_j), "mean_power_w": s.mean_power_w, "peak_power_w": s.peak_power_w,
             "peak_current_a": s.peak_current_a, "battery_life_h": s.battery_life_h,
             "odometry_error_mm": {"mean": s.odometry_error_mm[0], "p95": s.odometry_error_mm[1]}}
            for s in sums
        ],
        "welch": {k: None if w is None else {"t": w.t, "df": w.df, "p": w.p, "hedges_g": w.hedges_g}
                  for k, w in tests.items()},
    }
    return json.dumps(data, indent=1, sort_keys=True) + "\n"
