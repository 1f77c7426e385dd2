"""``bvq hil``: drive the simulated robot with a real (or simavr/QEMU) board's decisions."""

from __future__ import annotations

import click

from bvq.boards import names, target_of
from bvq.cli.render_cmd import EVERY, hil_recorder, save
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import robot_for


@click.command("hil")
@click.option("--port", "-p", "ports", required=True, multiple=True,
              help="serial port of the board running bvq firmware (HIL-capable); repeat it to drive several boards "
                   "in one arena, one robot each (--scenario swap, crossing or a maze)")
@click.option("--baud", "-b", type=click.IntRange(1, 12_000_000), default=115200, show_default=True)
@click.option("--policy", "policy_path", default=None, type=click.Path(exists=True, dir_okay=False),
              help="the policy file the board's firmware was exported from [default: the shipped one]")
@click.option("--scenario", default="static", show_default=True)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="episode seed (same seed: same world)")
@click.option("--robot", "robot_paths", type=click.Path(dir_okay=False), multiple=True,
              help="robot profile (robot.toml) [default: the shipped robot]; its geometry must be the policy's; "
                   "with several ports, one per board in port order (the last one for the rest)")
@click.option("--target", "targets", type=click.Choice(names(lambda b: b.target and b.ticks)), multiple=True,
              help="the board the firmware runs on [default: the robot profile's]; with several ports, one for "
                   "all or one per port (mixed targets)")
@click.option("--max-steps", type=int, help="cap the episode (default: the scenario's)")
@click.option("--compare/--no-compare", default=True, show_default=True,
              help="also run the pure-Python controller and demand identical decisions, tick for tick")
@click.option("--gif", "gif_path", metavar="FILE.gif", help="also draw the board's episode (as bvq render does)")
@click.option("--online-learning", "episodes", type=click.IntRange(min=1), default=None, metavar="EPISODES",
              help="an online-learning board learns on this many episodes (seeds --seed, --seed + 1, ...) from its "
                   "learner's boot state; its table, read back, must be the Python learner's on the same episodes")
@click.option("--zeros", is_flag=True, help="with --online-learning: the firmware starts from zeros (export --zeros)")
@click.option("--no-trim", is_flag=True, help="with --online-learning: the firmware learns no wheel trim (export --no-trim)")
@click.option("--no-floor", is_flag=True,
              help="with --online-learning: the firmware learns no Sharp floor (export --no-floor)")
def command(ports, baud, policy_path, scenario, seed, robot_paths, targets, max_steps, compare, gif_path, episodes,
            zeros, no_trim, no_floor):
    """Firmware in the loop: the board decides, the simulator moves."""
    if len(ports) > 1:
        from bvq.cli.hil_arena import run  # deferred: pymunk and pyserial, as below

        return run(ports, baud, policy_path, scenario, seed, robot_paths, targets, max_steps, compare, gif_path,
                   episodes)
    if len(robot_paths) > 1 or len(targets) > 1:
        raise BvqError("--robot and --target are given once per board: one --port, one of each")
    port = ports[0]
    robot_path, target = (robot_paths or (None,))[0], (targets or (None,))[0]
    # deferred: the simulator (pymunk) and pyserial, which no other command's start should load
    from bvq.hil.controller import check_hears_host
    from bvq.hil.episode import hil_config, run_hil
    from bvq.telemetry.link import Link

    path = str(resolve_policy(policy_path))
    pol = pf.load(path)
    robot = robot_for(pol, robot_path, path, target)
    check_hears_host(robot.board.name, port)
    cfg = hil_config(pol, scenario, max_steps)  # a bad input fails before the port opens
    if episodes is not None:
        return _learning(port, baud, pol, cfg, robot, range(seed, seed + episodes), compare, zeros, not no_trim,
                         not no_floor)
    recorder = hil_recorder(gif_path, path)
    link = Link(port, baud)
    try:
        run = run_hil(link, pol, cfg, robot, seed, compare, recorder.around if recorder else None)
    finally:
        link.close()
    res, rt, cyc = run.result, run.round_trip_s, run.cycles
    click.echo(f"hil: {run.ticks} ticks on {port}: {'goal reached' if res.success else 'goal not reached'}, "
               f"{res.collisions} collisions, path {res.path_length_m:.2f} m; round trip median "
               f"{1000 * rt[len(rt) // 2]:.2f} ms, max {1000 * rt[-1]:.2f} ms; board decide median {cyc[len(cyc) // 2]} cycles"
               + (f"; {run.resends} resends" if run.resends else ""))
    if run.python_ticks is not None:
        click.echo(f"hil: identical to the pure-Python run: {run.python_ticks}/{run.ticks} ticks, same decisions "
                   f"(state, action, duty, distances), same odometry (pose, bearing, arrival) and same trajectory")
    if recorder:
        n, size = save(gif_path, recorder.recording(f"HIL on {port}: {scenario}, seed {seed}"), EVERY)
        click.echo(f"hil: drew {n} frames to {gif_path}, {size / 1e6:.2f} MB")


def _learning(port, baud, policy, cfg, robot, seeds, compare: bool, zeros: bool, trims: bool,
              floors: bool = True) -> None:
    """``--online-learning``: the board's episodes, then (``compare``) the simulator's learning loop
    on the same episodes; the tables, the Sharp floors and every trajectory must be the same."""
    # deferred: the simulator (pymunk) and pyserial, which no other command's start should load
    from bvq.hil.learning import run_learning
    from bvq.learn.online import episode, start
    from bvq.sim.world import World
    from bvq.telemetry.link import Link

    link = Link(port, baud)
    try:
        run = run_learning(link, policy, cfg, robot, seeds)
    finally:
        link.close()
    goals = sum(r.success for r in run.results)
    click.echo(f"hil: {len(run.results)} learning episodes, {run.ticks} ticks on {port}: {goals} goals reached; "
               f"the board's table after them: {run.updates} updates")
    if not compare:
        return
    lp, on = start(policy, {"trim": trims, "floor": floors}, zeros, robot)
    learning = on.learning
    world = World(cfg, policy.pipeline(target_of(robot.board.name)), record=True, robot=robot)
    for k, s in enumerate(seeds):
        episode(world, world.pipeline, on, s, s)
        if list(world.trajectory) != run.trajectories[k]:
            raise BvqError(f"HIL and Python learning runs drive differently in episode {k} (seed {s})")
    if run.table != learning.q or run.updates != learning.updates:
        bad = sum(a != b for a, b in zip(run.table, learning.q))
        raise BvqError(f"the board's table differs from the Python learner's in {bad} of {len(learning.q)} entries "
                       f"({run.updates} against {learning.updates} updates)")
    mine = on.floor.f if on.floor is not None else None
    if run.floor != mine:
        raise BvqError(f"the board's Sharp floors are {run.floor}, the Python learner's {mine} (--no-floor must match "
                       "the firmware's export)")
    click.echo(f"hil: byte-identical to the Python learner: all {len(learning.q)} entries of the table "
               f"({learning.updates} updates){_floors_text(mine)} and every trajectory of the {len(run.results)} "
               "episodes")


def _floors_text(f: list[int] | None) -> str:
    return f", the Sharp floors ({f[0]}, {f[1]})" if f is not None else ""
