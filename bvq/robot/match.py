"""The robot a command runs, checked against the robot a policy was trained for.

A table learned for one sensor geometry, body, drive, encoder or ADC decides differently on
another: every command that runs a policy on a robot (evaluate, export, hil, render, experiment)
refuses a profile whose geometry hash differs from the one the policy file records, naming the
first setting that differs. Pins, the driver, the goal and the name may differ freely.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from bvq.boards import get_board
from bvq.errors import BvqError
from bvq.pipeline.policy import Policy
from bvq.robot.io import from_dict, load
from bvq.robot.profile import RobotProfile, validate


def trained_for(policy: Policy, where: str = "policy") -> RobotProfile:
    """The profile the policy records (an empty record is the shipped robot)."""
    try:
        return from_dict(policy.robot)
    except BvqError as e:
        raise BvqError(f"{where}: its recorded {e}") from None


def robot_for(policy: Policy, path: str | Path | None, where: str = "policy", board: str | None = None) -> RobotProfile:
    """``--robot`` (or the shipped profile), on ``board`` if one is named (with that board's own
    pins), if its geometry is the one the policy was trained for."""
    robot = load(path)
    mine = trained_for(policy, where)
    if robot.geometry_sha != mine.geometry_sha:
        key = first_difference(mine.geometry(), robot.geometry())
        src = f"--robot {path}" if path else "the shipped robot profile"
        raise BvqError(f"{where} was trained for another robot geometry than {src} ({key}: "
                       f"{_get(mine.geometry(), key)!r} there, {_get(robot.geometry(), key)!r} here); "
                       "give --robot the profile it was trained with")
    if board is not None and board != robot.board.name:
        robot = validate(on_board(replace(robot, board=replace(robot.board, name=board, pins={}))))
    return robot


def on_board(robot: RobotProfile, board: str | None = None) -> RobotProfile:
    """The robot as ``board`` (default: its own) runs it: a board with no encoder inputs at all
    (the ATtiny85's ``encoder_kinds`` are only "none") dead-reckons from its duties whatever
    encoders the wheels carry, so its firmware, the simulated board and HIL's twin all run the
    open-loop odometry."""
    b = get_board(board or robot.board.name)
    if robot.has_encoders and b.ticks and b.encoder_kinds == ("none",):
        return replace(robot, encoders=replace(robot.encoders, kind="none"))
    return robot


def first_difference(a: dict, b: dict, prefix: str = "") -> str:
    for k in sorted(set(a) | set(b)):
        x, y = a.get(k), b.get(k)
        if isinstance(x, dict) and isinstance(y, dict):
            found = first_difference(x, y, f"{prefix}{k}.")
            if found:
                return found
        elif x != y:
            return prefix + k
    return ""


def _get(d: dict, key: str):
    for part in key.split("."):
        d = d.get(part) if isinstance(d, dict) else None
    return d
