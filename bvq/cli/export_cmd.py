"""``bvq export``: a policy file -> firmware folder for the Mega, the Blue Pill or any C target."""

from __future__ import annotations

import dataclasses

import click

from bvq import atomic
from bvq.boards import DEFAULT_BOARD, get_board, names
from bvq.cli.options import robot_option
from bvq.codegen.export import DEFAULT_NAME, ExportOptions, export, pipeline_target, quantization_report
from bvq.codegen.online import SAVE_EVERY, OnlineOptions, online_summary
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import robot_for, validate

_D = get_board(DEFAULT_BOARD).default_options().pins


@click.command("export")
@click.option("--target", type=click.Choice(names()), default=None,
              help="the board to generate for [default: the robot profile's]")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy JSON (default: the shipped bvq/data/default_policy.json)")
@robot_option
@click.option("-o", "--out", "out_dir", type=click.Path(file_okay=False), required=True,
              help="output folder (created; replaced only if bvq wrote it, or with --force)")
@click.option("--name", default=DEFAULT_NAME, show_default=True, help="sketch / project name (a C identifier)")
@click.option("--force", is_flag=True, help="replace a non-empty folder bvq did not write")
@click.option("--goal", type=(int, int), default=None, metavar="X Y",
              help="the goal, mm ahead and left of the start pose [the profile's]")
@click.option("--pwm-left", type=int, help=f"PWM pin, left motor (PWMA/ENA) [profile's; Mega {_D['pwm_left']}]")
@click.option("--pwm-right", type=int, help=f"PWM pin, right motor (PWMB/ENB) [profile's; Mega {_D['pwm_right']}]")
@click.option("--in-left", type=(int, int), default=None, help="direction pins AIN1 AIN2 (L298N: IN1 IN2) [profile's]")
@click.option("--in-right", type=(int, int), default=None, help="direction pins BIN1 BIN2 (L298N: IN3 IN4) [profile's]")
@click.option("--stby", type=int, help="TB6612 STBY pin; -1 for none (L298N) [profile's]")
@click.option("--fqbn", default="", help="sketch.yaml default board [the board's own]")
@click.option("--header-target", type=click.Choice(names(lambda b: b.target)), default=DEFAULT_BOARD,
              show_default=True, help="the board whose ADC/PWM a c-header export decides with")
@click.option("--no-telemetry", is_flag=True, help="firmware without serial telemetry/HIL")
@click.option("--no-host-commands", is_flag=True,
              help="a frozen robot that only talks: telemetry out, nothing received is read (no HIL, GOAL, LEARN)")
@click.option("--online-learning", is_flag=True,
              help="the board learns on its own: an int16 table in RAM, kept over power cuts (docs/online.md)")
@click.option("--zeros", is_flag=True, help="with --online-learning: start from a zero table, not the int8 one")
@click.option("--save-every", type=int, default=SAVE_EVERY, show_default=True,
              help="with --online-learning: updates between saves of the table (and a save at each arrival)")
@click.option("--no-trim", is_flag=True,
              help="with --online-learning: no wheel trim (learned from the encoders by default)")
@click.option("--frozen-table", is_flag=True,
              help="with --online-learning: the table does not learn, only the wheel trim and the Sharp floor do")
@click.option("--no-floor", is_flag=True,
              help="with --online-learning: no Sharp floor (each sensor's offset, learned by default)")
def command(target, policy_path, robot_path, out_dir, name, force, goal, pwm_left, pwm_right, in_left, in_right,
            stby, fqbn, header_target, no_telemetry, no_host_commands, online_learning, zeros, save_every, no_trim,
            frozen_table, no_floor) -> None:
    """Generate firmware from a policy for a robot: int8 Q-table, LUT, odometry, bvq_decide() and
    the board code. The pins, the wheelbase, the encoders and the goal come from the robot profile
    (the pin and --goal options override it); a policy trained for another geometry is refused."""
    online = online_options(online_learning, zeros, save_every, no_trim, frozen_table, no_floor)  # bad combos before any work
    if no_host_commands and no_telemetry:
        raise BvqError("--no-host-commands builds a frozen robot that only talks: not with --no-telemetry "
                       "(there is no link at all)")
    path = resolve_policy(policy_path)
    atomic.check_folder_output("-o", out_dir, {"--policy": path, "--robot": robot_path})
    policy = pf.load(path)
    on = target if target and get_board(target).ticks else None  # a bare core keeps the profile's board
    robot = robot_for(policy, robot_path, str(path), board=on)
    if goal is not None:
        robot = _with_goal(robot, goal)
    pins = {k: v for k, v in (("pwm_left", pwm_left), ("pwm_right", pwm_right), ("stby", stby)) if v is not None}
    for side, pair in (("left", in_left), ("right", in_right)):
        if pair is not None:
            pins.update({f"in1_{side}": pair[0], f"in2_{side}": pair[1]})
    opts = ExportOptions(name=name, robot=robot, pins=pins, fqbn=fqbn, header_target=header_target,
                         online=online)
    if no_telemetry:
        opts = dataclasses.replace(opts, telemetry=None)
    elif no_host_commands:
        opts = dataclasses.replace(opts, telemetry=dataclasses.replace(opts.telemetry, host_commands=False))
    board = target or robot.board.name
    out, qz, files = export(policy, board, out_dir, opts, force=force)
    click.echo(f"exported {board} from {path} for robot {robot.name} to {out} ({len(files)} files); goal "
               f"({robot.goal.x_mm:g}, {robot.goal.y_mm:g}) mm")
    click.echo(quantization_report(qz))
    if opts.online is not None:
        click.echo(online_summary(policy, opts.online, robot, pipeline_target(get_board(board), opts).pwm_max))


def online_options(on: bool, zeros: bool, save_every: int, no_trim: bool = False, frozen_table: bool = False,
            no_floor: bool = False):
    """The online-learning options, or None; the learning options alone are an error."""
    if not on:
        if zeros or save_every != SAVE_EVERY or no_trim or frozen_table or no_floor:
            raise BvqError("--zeros, --save-every, --no-trim, --frozen-table and --no-floor are for --online-learning")
        return None
    return OnlineOptions(zeros=zeros, save_every=save_every, trim=not no_trim, table=not frozen_table,
                         floor=not no_floor)


def _with_goal(robot, goal):
    r = dataclasses.replace(robot, goal=dataclasses.replace(robot.goal, x_mm=float(goal[0]), y_mm=float(goal[1])))
    try:
        return validate(r)
    except BvqError as e:
        raise BvqError(f"--goal {goal[0]} {goal[1]}: {e}") from None
