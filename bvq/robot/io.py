"""Reading and writing robot profiles: TOML in, TOML out (commented), and the policy file's record."""

from __future__ import annotations

import dataclasses
import textwrap
import typing
from pathlib import Path

from bvq import tomlfile
from bvq.boards import get_board
from bvq.errors import BvqError
from bvq.robot.profile import WHERE, OdometryCal, RobotProfile, validate
from bvq.settings import apply, field_docs

#: the shipped robot: every field at its default
DEFAULT = validate(RobotProfile())


def load(path: str | Path | None) -> RobotProfile:
    """The profile in ``path`` (laid over the defaults, then checked), or the shipped one."""
    if path is None:
        return DEFAULT
    if not str(path):
        raise BvqError("--robot is empty: give a robot.toml, or leave the option out for the shipped robot")
    return validate(apply(RobotProfile(), tomlfile.read(path, WHERE), WHERE))


def from_dict(data: dict) -> RobotProfile:
    """A profile a policy file recorded (its errors name the profile's keys)."""
    return validate(apply(RobotProfile(), data, WHERE))


def toml_text(p: RobotProfile = DEFAULT) -> str:
    """``p`` as a TOML file with every field's doc as a comment above it."""
    out = ["# bvq robot profile: the robot the simulator trains and evaluates and the firmware drives.",
           "# Millimetres and degrees; angles counter-clockwise from the nose (left positive).",
           "# `bvq robot check FILE` validates it; docs/robot.md explains every field.", ""]
    _table(p, "", out, skip=() if p.odometry != OdometryCal() else ("odometry",))
    text = "\n".join(out).rstrip() + "\n"
    if not p.board.pins:  # show the board's own pins, commented, where a user would change them
        defaults = "\n".join(f"# {k} = {v}" for k, v in board_pins(p).items())
        text = text.replace("are fixed).\n", "are fixed).\n" + defaults + ("\n" if defaults else ""), 1)
    return text


def board_pins(p: RobotProfile) -> dict[str, int]:
    """The pins the profile's board uses by default, by role (empty for fixed-pin boards)."""
    return get_board(p.board.name).pin_defaults(p.encoders.kind)


def _table(obj, prefix: str, out: list[str], skip: tuple[str, ...] = ()) -> None:
    """``skip``: tables left out (an uncalibrated [odometry]: a file without it reads the same)."""
    docs = field_docs(type(obj))
    hints = typing.get_type_hints(type(obj))
    nested = []
    for f in dataclasses.fields(obj):
        if f.name in skip:
            continue
        v = getattr(obj, f.name)
        if f.metadata.get("omit_empty") and not v:  # an optional table not given (a unit's curve)
            continue
        if dataclasses.is_dataclass(v):
            nested.append((f.name, v))
            continue
        if typing.get_origin(hints[f.name]) is not None and isinstance(v, dict):
            nested.append((f.name, v))
            continue
        if f.name in docs:
            out.extend(f"# {line}" for line in _wrap(docs[f.name]))
        out.append(f"{f.name} = {_value(v)}")
    for name, v in nested:
        key = f"{prefix}{name}"
        out += ["", f"[{key}]"]
        if dataclasses.is_dataclass(v):
            doc = (type(v).__doc__ or "").strip().splitlines()[0]
            if doc:
                out.insert(len(out) - 1, f"# {doc}")
            _table(v, key + ".", out)
        else:
            parent_docs = field_docs(type(obj))
            out.extend(f"# {line}" for line in _wrap(parent_docs.get(name, "")))
            out.extend(f"{k} = {_value(x)}" for k, x in v.items())


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _wrap(text: str, width: int = 96) -> list[str]:
    return textwrap.wrap(text, width) if text else []
