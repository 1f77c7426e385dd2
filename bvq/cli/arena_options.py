"""What ``bvq render --robots N`` (and the arena's other commands) read: the robot count, the
profiles, explicit starts and goals, turned into an arena's world and placement."""

from __future__ import annotations

import click

from bvq.errors import BvqError
from bvq.robot import robot_for


def _numbers(opt: str, n: int, names: str):
    """A click callback: each value of a repeated option as ``n`` comma-separated numbers."""

    def parse(_ctx, _param, values):
        out = []
        for v in values:
            try:
                nums = tuple(float(x) for x in v.split(","))
            except ValueError:
                nums = ()
            if len(nums) != n:
                raise click.BadParameter(f"{v!r} is not {names} (numbers separated by commas)", param_hint=opt)
            out.append(nums)
        return tuple(out)

    return parse


def arena_options(f):
    """``--robots``, ``--start`` and ``--goal`` (``--robot`` is the command's, repeatable)."""
    f = click.option("--goal", "goals", multiple=True, metavar="X,Y", callback=_numbers("--goal", 2, "X,Y in m"),
                     help="with --start: each robot's goal, in robot order")(f)
    f = click.option("--start", "starts", multiple=True, metavar="X,Y,THETA",
                     callback=_numbers("--start", 3, "X,Y,THETA in m and rad"),
                     help="each robot's start, in robot order, instead of the scenario's placement")(f)
    return click.option("--robots", type=click.IntRange(1, 8), default=None,
                        help="several robots in one arena: every robot, its beams and its goal are drawn; "
                             "--scenario swap or crossing, or any world scenario's maze")(f)


def check_single(robots, robot_paths, starts, goals) -> None:
    """Without ``--robots``: one ``--robot`` at most and no starts or goals."""
    if robots is None and (len(robot_paths) > 1 or starts or goals):
        what = "--start/--goal" if starts or goals else f"--robot given {len(robot_paths)} times"
        raise BvqError(f"{what}: that is for several robots; add --robots N")


def arena_world(policy, policy_path: str, scenario: str, robots: int, robot_paths, targets, max_steps, starts, goals):
    """(config, placement, profiles) of an arena for ``policy``: the scenario's, measured by each
    board's odometry (as ``bvq hil`` and a one-robot render are), with the given starts and goals.
    ``targets``: none (each profile's board), one for every robot, or one per robot."""
    from bvq.hil.episode import hil_config  # deferred: pymunk; `bvq --help` loads none of it
    from bvq.sim.arena import arena_scenario, profiles_for
    from bvq.sim.arena_layout import ArenaSpec, check_spec

    if len(robot_paths) > robots:
        raise BvqError(f"--robot is given {len(robot_paths)} times for {robots} robots: give at most one per robot")
    if len(targets) not in (0, 1, robots):
        raise BvqError(f"--target is given {len(targets)} times for {robots} robots: give one, or one per robot")
    cfg, spec = arena_scenario(scenario, robots)
    cfg = hil_config(policy, scenario, max_steps, base=cfg)
    if starts or goals:
        spec = ArenaSpec("given", robots, tuple(starts), tuple(goals))
    check_spec(spec)
    paths = profiles_for(robots, list(robot_paths) or [None])
    boards = list(targets) * robots if len(targets) == 1 else list(targets) or [None] * robots
    return cfg, spec, [robot_for(policy, p, policy_path, t) for p, t in zip(paths, boards)]
