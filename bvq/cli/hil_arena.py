"""``bvq hil --port P1 --port P2 ...``: several boards (real, or ``bvq emulate``; mixed targets) in
one simulated arena (:mod:`bvq.hil.arena`), each board's run checked against Python tick for tick."""

from __future__ import annotations

import contextlib

import click

from bvq import atomic
from bvq.boards import target_of
from bvq.cli.arena_options import arena_world
from bvq.errors import BvqError
from bvq.hil.arena import boards, check_ports, run_arena_hil
from bvq.hil.controller import check_hears_host
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.sim.arena import Arena
from bvq.telemetry import link
from bvq.viz.arena_sources import ArenaRecorder


def run(ports, baud, policy_path, scenario, seed, robot_paths, targets, max_steps, compare, gif_path,
        episodes) -> None:
    """Every input checked before the first port opens; then one episode with every board."""
    check_ports(ports)
    if episodes is not None:
        raise BvqError("--online-learning drives one board: give one --port")
    path = str(resolve_policy(policy_path))
    pol = pf.load(path)
    cfg, spec, profiles = arena_world(pol, path, scenario, len(ports), robot_paths, targets, max_steps, (), ())
    pipes = [pol.pipeline(target_of(p.board.name)) for p in profiles]
    Arena(cfg, spec, profiles, pipes).placed(seed)  # the arena's own errors, before the first port opens
    for p, prof in zip(ports, profiles):
        check_hears_host(prof.board.name, p)
    if gif_path:
        atomic.check_outputs({"--gif": gif_path}, {"--policy": policy_path})
        atomic.check_suffix("--gif", gif_path, ".gif")
    with contextlib.ExitStack() as stack:
        links = {}
        for p in ports:
            links[p] = link.Link(p, baud)  # looked up at the call: a test's stand-in boards replace it
            stack.callback(links[p].close)
        out = _drive(links, pipes, pol, cfg, spec, profiles, seed, compare, gif_path, scenario)
    _report(out, compare, gif_path)


def _drive(links, pipes, pol, cfg, spec, profiles, seed, compare, gif_path, scenario):
    hils = boards(links, pipes)
    rec = ArenaRecorder(hils, lambda board: board.steps[-1].decision) if gif_path else None
    run = run_arena_hil(links, pol, cfg, spec, profiles, seed, compare, rec.observe if rec else None, hils)
    title = f"HIL on {len(links)} boards: {scenario}, seed {seed}"
    return run, (rec.recording(title) if rec else None)


def _report(out, compare: bool, gif_path) -> None:
    run, recording = out
    for k, b in enumerate(run.boards):
        r, rt, cyc = b.result, b.round_trip_s, b.cycles
        click.echo(f"hil: board {k} on {b.port}: {b.ticks} ticks, {'goal reached' if r.success else 'goal not reached'}, "
                   f"{r.collisions} collisions ({r.robot_contacts} with robots), path {r.path_length_m:.2f} m; "
                   f"round trip median {1000 * rt[len(rt) // 2]:.2f} ms; board decide median {cyc[len(cyc) // 2]} cycles"
                   + (f"; {b.resends} resends" if b.resends else ""))
    if compare:
        click.echo(f"hil: every board identical to the pure-Python run: "
                   + ", ".join(f"{b.python_ticks}/{b.ticks}" for b in run.boards)
                   + " ticks, same decisions, odometry (pose, bearing, arrival) and trajectories")
    if recording is not None:
        from bvq.cli.render_cmd import EVERY, save  # deferred: matplotlib
        from bvq.viz.arena_render import render_arena

        n, size = save(gif_path, recording, EVERY, render_arena)
        click.echo(f"hil: drew {n} frames to {gif_path}, {size / 1e6:.2f} MB")
