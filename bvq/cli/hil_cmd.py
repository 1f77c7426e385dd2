"""``bvq hil``: drive the simulated robot with a real (or simavr/QEMU) board's decisions."""

from __future__ import annotations

import click

from bvq.errors import BvqError
from bvq.pipeline.targets import TARGETS


@click.command("hil")
@click.option("--port", "-p", required=True, help="serial port of the board running bvq firmware (HIL-capable)")
@click.option("--baud", "-b", type=int, default=115200, show_default=True)
@click.option("--policy", "policy_path", required=True, type=click.Path(exists=True, dir_okay=False),
              help="the policy file the board's firmware was exported from")
@click.option("--scenario", default="static", show_default=True)
@click.option("--seed", type=int, default=0, show_default=True, help="episode seed (same seed: same world)")
@click.option("--target", type=click.Choice(sorted(TARGETS)), default="arduino-mega", show_default=True)
@click.option("--max-steps", type=int, help="cap the episode (default: the scenario's)")
@click.option("--compare/--no-compare", default=True, show_default=True,
              help="also run the pure-Python controller and demand identical decisions, tick for tick")
def command(port, baud, policy_path, scenario, seed, target, max_steps, compare):
    """Firmware in the loop: the board decides, the simulator moves."""
    from dataclasses import replace

    from bvq.controllers.episode import run_episode
    from bvq.hil.controller import HilController, RecordingQBV, compare_runs
    from bvq.pipeline import policy as pf
    from bvq.sim.config import load_config
    from bvq.sim.world import World
    from bvq.telemetry.link import Link

    pol = pf.load(policy_path)
    pipe = pol.pipeline(target)
    cfg = load_config(scenario)
    if cfg.sensor.target != target:
        cfg = replace(cfg, sensor=replace(cfg.sensor, target=target))
    if max_steps is not None:
        if max_steps < 1:
            raise BvqError("--max-steps must be at least 1")
        cfg = replace(cfg, max_steps=max_steps)
    link = Link(port, baud)
    hil = HilController(link, pipe.target.pwm_max)
    try:
        res_h = run_episode(World(cfg, pipe, record=True), hil, seed, record=True)
        hil.close()
    finally:
        link.close()
    rt = sorted(hil.round_trip_s)
    cyc = sorted(hil.cycles)
    click.echo(f"hil: {len(hil.steps)} ticks on {port}: {'goal reached' if res_h.success else 'goal not reached'}, "
               f"{res_h.collisions} collisions, path {res_h.path_length_m:.2f} m; round trip median "
               f"{1000 * rt[len(rt) // 2]:.2f} ms, max {1000 * rt[-1]:.2f} ms; board decide median {cyc[len(cyc) // 2]} cycles"
               + (f"; {hil.resends} resends" if hil.resends else ""))
    if not compare:
        return
    py = RecordingQBV(pipe, pol.q, decision_ticks=1, quantized=True)
    res_p = run_episode(World(cfg, pipe, record=True), py, seed, record=True)
    first, detail, traj_eq = compare_runs(py.steps, hil.steps, res_p.trajectory, res_h.trajectory)
    if first is not None:
        raise BvqError(f"HIL and Python runs differ at {detail}")
    if not traj_eq:
        raise BvqError("HIL and Python runs made the same decisions but the trajectories differ")
    click.echo(f"hil: identical to the pure-Python run: {len(py.steps)}/{len(hil.steps)} ticks, same decisions "
               f"(state, action, duty, distances) and same trajectory")
