"""``bvq render``: an episode you can watch, as a GIF or an MP4.

A simulated episode (the policy's int8 Q-BV, as the robot runs it, or any registered controller)
or a ``bvq monitor --csv`` log; ``bvq hil --gif`` draws a board-driven episode the same way.
The output is checked before anything runs and written atomically.
"""

from __future__ import annotations

from pathlib import Path

import click

from bvq import atomic
from bvq.boards import DEFAULT_BOARD, names, target_of
from bvq.cli.arena_options import arena_options, check_single
from bvq.cli.options import progress
from bvq.errors import BvqError
from bvq.experiments.registry import LABELS, NEEDS_POLICY, controller_in_world
from bvq.pipeline import policy as pf
from bvq.pipeline.actions import ACTION_SETS, get_action_set
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import robot_for

EVERY = 8  #: ticks per drawn frame: at 25 fps the 50 Hz episode plays 6.25x as fast as it ran


@click.command("render")
@click.option("--policy", "policy_path", metavar="FILE", default=None,
              help="policy file [default: the packaged bvq/data/default_policy.json]")
@click.option("--scenario", default="static", show_default=True, help="the world (for --csv: the robot's geometry)")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="episode seed (same seed: same bytes)")
@click.option("--controller", type=click.Choice(sorted(LABELS)), default=None,
              help="who drives [default: qbv_int8, the policy's int8 table as the robot runs it]")
@click.option("--robot", "robot_paths", multiple=True, type=click.Path(dir_okay=False), metavar="FILE",
              help="robot profile (robot.toml) [default: the shipped robot]; with --robots, one per robot in "
                   "robot order (the last one drives the rest)")
@arena_options
@click.option("--target", type=click.Choice(names(lambda b: b.target)), default=None,
              help="board whose ADC the world uses (for --csv: whose duty counts the log holds)")
@click.option("--max-steps", type=int, help="cap the episode (default: the scenario's)")
@click.option("--csv", "csv_path", metavar="LOG.csv", help="draw a `bvq monitor --csv` log instead")
@click.option("--actions", "action_set", type=click.Choice(sorted(ACTION_SETS)),
              help="action set naming a --csv log's actions [the --policy's: the shipped one's]")
@click.option("--every", type=click.IntRange(min=1), default=EVERY, show_default=True,
              help="draw every N-th tick; frames play at 25 fps")
@click.option("-o", "--output", required=True, metavar="FILE", help="*.gif, or *.mp4 (needs ffmpeg)")
def command(policy_path, scenario, seed, controller, robot_paths, robots, starts, goals, target, max_steps, csv_path,
            action_set, every, output):
    """Draw an episode: maze, robot, beams, contacts, goal, state and action on every frame."""
    from bvq.viz import encode  # deferred: pymunk, via bvq.viz; `bvq --help` loads none of it

    robot_path = robot_paths[0] if robot_paths else None
    atomic.check_outputs({"-o": output}, {"--policy": policy_path, "--csv": csv_path,
                                          **{f"--robot {p}": p for p in robot_paths}})
    encode.check_format("-o", output)
    check_single(robots, robot_paths, starts, goals)
    if robots is not None:
        if csv_path:
            raise BvqError("--csv draws one robot's log; leave out --robots")
        from bvq.cli.render_arena import record  # deferred with the rest: pymunk
        from bvq.viz.arena_render import render_arena

        rec, what = record(policy_path, scenario, seed, controller or "qbv_int8", robot_paths, robots, starts, goals,
                           target, max_steps)
        n, size = save(output, rec, every, render_arena)
        return click.echo(f"render: {n} frames ({len(rec.frames)} ticks, 1 frame per {every} ticks, {encode.FPS} fps) "
                          f"to {output}, {size / 1e6:.2f} MB; {what}")
    if csv_path:
        if controller or max_steps is not None:
            raise BvqError("--csv draws a recorded log; --controller and --max-steps are for a simulation")
        if action_set and policy_path:
            raise BvqError("--actions names a log's actions itself; give it or --policy, not both")
        rec = _log(csv_path, scenario, target, action_set or _policy_actions(policy_path))
    else:
        rec = _simulation(policy_path, scenario, seed, controller or "qbv_int8", target, max_steps, robot_path)
    n, size = save(output, rec, every)
    end = rec.frames[-1]
    click.echo(f"render: {n} frames ({len(rec.frames)} ticks, 1 frame per {every} ticks, {encode.FPS} fps) "
               f"to {output}, {size / 1e6:.2f} MB; {'goal reached, ' if end.reached else ''}{end.contacts} contacts")


def _simulation(policy_path, scenario, seed, controller, target, max_steps, robot_path):
    from bvq.hil.episode import hil_config  # deferred with the rest: pymunk; `bvq --help` loads none of it
    from bvq.viz.sources import simulate

    path = resolve_policy(policy_path)
    pol = pf.load(path)
    robot = robot_for(pol, robot_path, str(path), target)
    cfg = hil_config(pol, scenario, max_steps)
    ctrl, world = controller_in_world(controller, pol, cfg, robot)
    who = LABELS[controller] + (f", policy {pol.variant}" if controller in NEEDS_POLICY else "")
    return simulate(ctrl, world, seed, f"{scenario}, seed {seed}: {who}")


def _policy_actions(policy_path: str | None) -> str:
    """The action set of the policy that ran (``--policy``, or the shipped one)."""
    return pf.load(resolve_policy(policy_path)).actions


def _log(csv_path, scenario, target, action_set):
    from bvq.sim.config import load_config  # deferred with the rest: pymunk
    from bvq.sim.world import World
    from bvq.viz.sources import from_log, log_scene

    action_names = tuple(a.name for a in get_action_set(action_set).actions)
    scene = log_scene(World(load_config(scenario)), action_names, target_of(target or DEFAULT_BOARD).pwm_max,
                      f"telemetry log {Path(csv_path).name}")
    return from_log(csv_path, scene)


def save(output: str, rec, every: int, draw=None) -> tuple[int, int]:
    """Draw (with ``draw``, default :func:`bvq.viz.render.render`) and write ``rec`` with a
    progress bar on stderr; returns (frames, bytes)."""
    from bvq.viz import encode  # deferred: pymunk, via bvq.viz
    from bvq.viz.render import pick

    total = len(pick(len(rec.frames), every))
    with progress("rendering") as bar:
        task = bar.add_task("render", total=total, info="")
        return encode.save(output, rec, every, lambda: bar.advance(task), *([draw] if draw else []))


def hil_recorder(gif_path: str | None, policy_path: str):
    """For ``bvq hil --gif``: the recorder to wrap the board's controller in (its decisions are
    the board's), after checking the GIF can be written; None without ``--gif``."""
    from bvq.viz.sources import Recorder  # deferred: pymunk

    if not gif_path:
        return None
    atomic.check_outputs({"--gif": gif_path}, {"--policy": policy_path})
    atomic.check_suffix("--gif", gif_path, ".gif")
    return Recorder(lambda board: board.steps[-1].decision)
