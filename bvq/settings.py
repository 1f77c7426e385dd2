"""Typed settings from TOML: frozen dataclasses whose fields carry their own range, read with
one loader, so every bad key, type or value is one line naming the key.

A field declares what it accepts beside its default::

    mass_kg: float = setting(0.5, lo=0, hi=50, unit="kg", positive=True)
    beam: str = setting("ray", choices=("ray", "cone"))

Nested dataclasses are TOML tables; ``tuple[...]`` fields are arrays; ``Mapping[str, int]``
fields are tables of integers (pin assignments). :func:`apply` lays a TOML-shaped dict over a
dataclass instance; :func:`check_ranges` checks every declared range, so a value set in code
(``dataclasses.replace``) is held to the same rules as one read from a file. Used by the robot
profile, the simulator config and the experiment plan.
"""

from __future__ import annotations

import ast
import collections.abc
import dataclasses
import inspect
import math
import textwrap
import typing
from dataclasses import field, fields, is_dataclass, replace
from typing import Any, Mapping

from bvq.errors import BvqError

#: what ``typing.get_origin`` gives for a ``Mapping[...]`` or ``dict[...]`` field
_MAPPINGS = (dict, collections.abc.Mapping)
#: the smallest value a must-be-positive number takes (1 um, 1 us, 1 mg: far below any robot's)
MIN_POSITIVE = 1e-6


def setting(default: Any, *, lo: float | None = None, hi: float | None = None, unit: str = "",
            positive: bool = False, choices: tuple | None = None, factory: Any = None,
            omit_empty: bool = False) -> Any:
    """A dataclass field with its allowed values: a closed range ``[lo, hi]`` (``positive``:
    also > 0), or ``choices``. A number without ``lo``/``hi`` is refused when it is not finite.
    ``omit_empty``: an optional table that :func:`to_dict` leaves out while it is empty, so that
    adding one changes no existing record or hash."""
    meta = {"lo": lo, "hi": hi, "unit": unit, "positive": positive, "choices": choices, "omit_empty": omit_empty}
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    if isinstance(default, (dict, list)):
        return field(default_factory=lambda: type(default)(default), metadata=meta)
    return field(default=default, metadata=meta)


def _fail(where: str, key: str, msg: str) -> None:
    raise BvqError(f"{where}: {key} {msg}")


def _number(where: str, key: str, typ: type, val: Any) -> Any:
    if isinstance(val, bool) or not isinstance(val, (int, float)) or (typ is int and not isinstance(val, int)):
        want = "an integer" if typ is int else "a number"
        _fail(where, key, f"must be {want}, got {type(val).__name__} {val!r}")
    return float(val) if typ is float else val


def _coerce(where: str, key: str, typ: Any, val: Any) -> Any:
    """``val`` as ``typ`` (ints are accepted for floats), or a one-line error."""
    if typ in (int, float):
        return _number(where, key, typ, val)
    if typ is bool:
        if not isinstance(val, bool):
            _fail(where, key, f"must be true or false, got {val!r}")
        return val
    if typ is str:
        if not isinstance(val, str):
            _fail(where, key, f"must be a string, got {type(val).__name__} {val!r}")
        return val
    origin = typing.get_origin(typ)
    if origin is tuple:
        if not isinstance(val, list):
            _fail(where, key, f"must be an array, got {type(val).__name__} {val!r}")
        item = typing.get_args(typ)[0]
        return tuple(_coerce(where, f"{key}[{i}]", item, v) for i, v in enumerate(val))
    if origin in _MAPPINGS:
        if not isinstance(val, dict):
            _fail(where, key, f"must be a [table], got {type(val).__name__} {val!r}")
        vt = typing.get_args(typ)[1]
        return {k: _coerce(where, f"{key}.{k}", vt, v) for k, v in val.items()}
    raise AssertionError(f"unhandled settings type {typ!r} for {key}")  # pragma: no cover


def apply(obj: Any, data: Mapping, where: str, prefix: str = "") -> Any:
    """``obj`` with the TOML-shaped ``data`` laid over it, keys and types checked (ranges are
    :func:`check_ranges`'s, so that they also hold for the fields ``data`` leaves alone)."""
    if not isinstance(data, Mapping):
        _fail(where, prefix.rstrip(".") or "the file", "must be a [table]")
    hints = typing.get_type_hints(type(obj))
    names = {f.name for f in fields(obj)}
    changes = {}
    for k, v in data.items():
        key = prefix + k
        if k not in names:
            _fail(where, key, f"is not a known setting (known: {', '.join(sorted(names))})")
        typ = hints[k]
        if is_dataclass(typ):
            if not isinstance(v, dict):
                _fail(where, key, "must be a [table]")
            changes[k] = apply(getattr(obj, k), v, where, f"{key}.")
        else:
            if isinstance(v, dict) and typing.get_origin(typ) not in _MAPPINGS:
                _fail(where, key, "is a value, not a [table]")
            changes[k] = _coerce(where, key, typ, v)
    return replace(obj, **changes)


def _check_one(where: str, key: str, meta: Mapping, val: Any) -> None:
    choices = meta.get("choices")
    if choices is not None and val not in choices:
        _fail(where, key, f"must be one of {', '.join(map(repr, choices))}, got {val!r}")
    if isinstance(val, bool) or not isinstance(val, (int, float)):
        return
    lo, hi, unit = meta.get("lo"), meta.get("hi"), meta.get("unit") or ""
    if meta.get("positive"):
        lo = MIN_POSITIVE if lo is None else max(lo, MIN_POSITIVE)  # a subnormal "positive" divides into infinity
    if not math.isfinite(val) or (lo is not None and val < lo) or (hi is not None and val > hi):
        if lo is None and hi is None:
            _fail(where, key, f"must be a finite number, got {val!r}")
        rng = f"[{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
        _fail(where, key, f"must be within {rng}{' ' + unit if unit else ''}, got {val!r}")


def check_ranges(obj: Any, where: str, prefix: str = "") -> Any:
    """Every field's declared range and choices, recursively; returns ``obj``."""
    for f in fields(obj):
        val = getattr(obj, f.name)
        key = prefix + f.name
        if is_dataclass(val):
            check_ranges(val, where, f"{key}.")
        elif isinstance(val, tuple):
            for i, v in enumerate(val):
                _check_one(where, f"{key}[{i}]", f.metadata, v)
        else:
            _check_one(where, key, f.metadata, val)
    return obj


def to_dict(obj: Any) -> dict:
    """JSON-able nested dict, the same shape a TOML file has (tuples become lists; an empty
    ``omit_empty`` field left out)."""
    return _prune(obj, json_ready(dataclasses.asdict(obj)))


def _prune(obj: Any, d: dict) -> dict:
    for f in fields(obj):
        v = getattr(obj, f.name)
        if f.metadata.get("omit_empty") and not v:
            del d[f.name]
        elif is_dataclass(v):
            _prune(v, d[f.name])
    return d


def json_ready(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_ready(v) for v in x]
    return x


def field_docs(cls: type) -> dict[str, str]:
    """The string under each field of a dataclass (its docstring in the source), by name."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    except (OSError, TypeError):  # pragma: no cover - no source (frozen app)
        return {}
    body = tree.body[0].body
    out = {}
    for a, b in zip(body, body[1:]):
        if isinstance(a, ast.AnnAssign) and isinstance(a.target, ast.Name) and isinstance(b, ast.Expr) \
                and isinstance(b.value, ast.Constant) and isinstance(b.value.value, str):
            out[a.target.id] = " ".join(b.value.value.split())
    return out
