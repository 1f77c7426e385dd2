"""The versioned policy file: float Q-table, pipeline names, the robot profile it was trained
for, config, training metadata, checksum.

JSON, written atomically, with a SHA-256 over the canonical body so a corrupt or edited file
is refused. No wall-clock data goes in, so the same training seed writes the same bytes.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bvq import atomic
from bvq.errors import BvqError
from bvq.pipeline.actions import Reflex, get_action_set
from bvq.pipeline.encoders import get_encoder
from bvq.pipeline.spec import MAX_DECISION_TICKS, Pipeline, build_pipeline
from bvq.pipeline.targets import Target

FORMAT = "bvq-policy"
#: 2: the robot profile is recorded (``robot``); version 1 files predate it
VERSION = 2
FIELDS = ("variant", "encoder", "actions", "reflex", "q", "robot", "config", "training")
#: Variant, encoder and action-set names: printed into C comments, READMEs and reports.
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,63}\Z")
#: The C reflex keeps range_mm - mm in a uint16_t.
MAX_REFLEX_RANGE_MM = 0xFFFF
#: PWM fraction per metre (the shipped reflexes use 2 and 3). At 100 the full duty is gone 1 cm
#: inside the range, and gain_q8 * proximity still fits the C's int32 on every target.
MAX_REFLEX_GAIN = 100.0
#: JSON nesting a policy may use (it needs 5); far deeper would overflow json's recursion.
MAX_DEPTH = 32


@dataclass
class Policy:
    q: list[list[float]]  #: n_states x n_actions, float
    encoder: str = "paper"
    actions: str = "paper"
    reflex: Reflex | None = None
    variant: str = "paper"
    #: the robot profile trained for, TOML-shaped (``{}``: the shipped default); bvq.robot reads it
    robot: dict[str, Any] = field(default_factory=dict)
    config: dict[str, Any] = field(default_factory=dict)  #: simulator/training config used
    training: dict[str, Any] = field(default_factory=dict)  #: seed, episodes, results

    def pipeline(self, target: Target) -> Pipeline:
        """The policy's pipeline for one board's ADC and PWM (``bvq.boards.target_of(name)``)."""
        return build_pipeline(self.encoder, self.actions, self.reflex, target=target,
                              decision_ticks=self.decision_ticks)

    @property
    def decision_ticks(self) -> int:
        """Control ticks per decision (1: the table decides every tick); :func:`check` made it an int."""
        return self.training.get("decision_ticks", 1)

    @property
    def tick_s(self) -> float | None:
        """The control tick the table was trained at (None: a file without a sim config)."""
        dt = self.config.get("sim", {}).get("dt_s")
        return None if dt is None else float(dt)

    def require_tick(self, dt_s: float, where: str, fix: str) -> None:
        """Refuse to run the table at another control tick: its states, rewards and reflex
        gains were learned per tick, so it would drive differently from what was evaluated."""
        t = self.tick_s
        if t is not None and not math.isclose(t, dt_s, rel_tol=1e-9):
            raise BvqError(f"policy was trained at a {1e3 * t:g} ms control tick but {where} runs at "
                           f"{1e3 * dt_s:g} ms: {fix}")


def _body(p: Policy) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "version": VERSION,
        "variant": p.variant,
        "encoder": p.encoder,
        "actions": p.actions,
        "reflex": None if p.reflex is None else {"gain": p.reflex.gain, "range_mm": p.reflex.range_mm},
        "q": [[float(v) for v in row] for row in p.q],
        "robot": p.robot,
        "config": p.config,
        "training": p.training,
    }


def _digest(body: dict[str, Any]) -> str:
    canon = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canon.encode()).hexdigest()


def dumps(p: Policy) -> str:
    check(p)
    body = _body(p)
    body["sha256"] = _digest(body)
    return json.dumps(body, indent=1, sort_keys=True, allow_nan=False) + "\n"


def save(p: Policy, path: str | Path) -> None:
    atomic.write_text(path, dumps(p))


def check(p: Policy) -> None:
    """Every field's type and range, shared by save and load: a bad file fails here, in one
    line, and never deep inside export, the simulator or a C compiler."""
    for what, name in (("variant", p.variant), ("encoder", p.encoder), ("action set", p.actions)):
        if not isinstance(name, str) or not NAME.match(name):
            raise BvqError(f"policy {what} {_show(name)} is not a name (letters, digits, . _ + -; at most 64)")
    _check_reflex(p.reflex)
    if not isinstance(p.robot, dict):
        raise BvqError("policy robot is not a JSON object (a robot profile)")
    _check_settings(p.config, p.training)
    if not isinstance(p.q, list) or not all(isinstance(r, list) for r in p.q):
        raise BvqError("policy Q-table is not a list of rows")
    n_states = get_encoder(p.encoder).n_states
    n_actions = len(get_action_set(p.actions).actions)
    if len(p.q) != n_states or any(len(r) != n_actions for r in p.q):
        raise BvqError(
            f"policy Q-table is not {n_states}x{n_actions} as encoder {p.encoder!r} "
            f"and action set {p.actions!r} need"
        )
    for s, row in enumerate(p.q):
        for a, v in enumerate(row):
            if _real(v) is None:
                raise BvqError(f"policy Q-table value at state {s}, action {a} is not a finite number")


def _check_reflex(r: Reflex | None) -> None:
    if r is None:
        return
    gain = _real(r.gain)
    if gain is None or abs(gain) > MAX_REFLEX_GAIN:
        raise BvqError(f"policy reflex gain {_show(r.gain)} is not a number in "
                       f"-{MAX_REFLEX_GAIN:g}..{MAX_REFLEX_GAIN:g} (PWM fraction per metre)")
    mm = r.range_mm
    if type(mm) is not int or not 0 <= mm <= MAX_REFLEX_RANGE_MM:
        raise BvqError(f"policy reflex range_mm {_show(mm)} is not a whole number in 0..{MAX_REFLEX_RANGE_MM}")


def _check_settings(config: Any, training: Any) -> None:
    """The two numbers the commands read back: the control tick and the ticks per decision."""
    for what, v in (("config", config), ("training", training)):
        if not isinstance(v, dict):
            raise BvqError(f"policy {what} is not a JSON object")
    sim = config.get("sim", {})
    if not isinstance(sim, dict):
        raise BvqError("policy config.sim is not a JSON object")
    dt = sim.get("dt_s", 1.0)
    if _real(dt) is None or dt <= 0:
        raise BvqError(f"policy config.sim.dt_s {_show(dt)} is not a positive number of seconds")
    ticks = training.get("decision_ticks", 1)
    if type(ticks) is not int or not 1 <= ticks <= MAX_DECISION_TICKS:
        raise BvqError(f"policy training.decision_ticks {_show(ticks)} is not a whole number 1..{MAX_DECISION_TICKS}")


def _real(v: Any) -> float | None:
    """``v`` as a finite float, else None (also for bools and ints too big for a float)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        f = float(v)
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _show(v: Any) -> str:
    """A value for an error line: short, whatever was in the file."""
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def _bad_value(x: Any, path: str = "", depth: int = 0) -> str | None:
    """The first NaN or infinity (the checksum cannot cover one) or nesting deep enough to
    overflow json's recursion in parsed JSON, as an error phrase; None if there is none."""
    if isinstance(x, float) and not math.isfinite(x):
        return f"field {path.lstrip('.')} has a non-finite value"
    if depth > MAX_DEPTH:
        return f"field {path.lstrip('.')[:40]}... nests deeper than {MAX_DEPTH} levels"
    items = x.items() if isinstance(x, dict) else enumerate(x) if isinstance(x, list) else ()
    for k, v in items:
        found = _bad_value(v, f"{path}.{k}" if isinstance(k, str) else f"{path}[{k}]", depth + 1)
        if found is not None:
            return found
    return None


def load(path: str | Path) -> Policy:
    path = Path(path)
    if path.exists() and not path.is_file():
        raise BvqError(f"{path}: not a policy file (a folder or a device)")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise BvqError(f"{path}: no such policy file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BvqError(f"{path}: cannot read policy file ({e.__class__.__name__})") from None
    return loads(text, str(path))


def loads(text: str, where: str = "policy") -> Policy:
    try:
        body = json.loads(text, parse_constant=lambda c: float(c))
    except json.JSONDecodeError as e:
        raise BvqError(f"{where}: not a policy file (corrupt or truncated JSON at line {e.lineno})") from None
    except (ValueError, RecursionError):  # an integer of over 4300 digits, or absurdly deep nesting
        raise BvqError(f"{where}: not a policy file (a number too long or lists nested too deep)") from None
    if not isinstance(body, dict) or body.get("format") != FORMAT:
        raise BvqError(f"{where}: not a bvq policy file")
    version = body.get("version")
    if type(version) is not int or version != VERSION:
        raise BvqError(f"{where}: policy file version {_show(version)}, this bvq reads version {VERSION}")
    want = body.pop("sha256", None)
    bad = _bad_value(body)
    if bad is not None:
        raise BvqError(f"{where}: policy {bad}")
    if want != _digest(body):
        raise BvqError(f"{where}: checksum mismatch (the file was edited or damaged)")
    missing = [k for k in FIELDS if k not in body]
    if missing:
        raise BvqError(f"{where}: policy file has no field {missing[0]!r}")
    extra = sorted(set(body) - set(FIELDS) - {"format", "version"})
    if extra:  # the exported firmware names the policy by a checksum of the known fields only
        raise BvqError(f"{where}: policy file has an unknown field {extra[0]!r}")
    reflex = body["reflex"]
    if reflex is not None and (not isinstance(reflex, dict) or sorted(reflex) != ["gain", "range_mm"]):
        raise BvqError(f"{where}: policy reflex is not null or {{\"gain\": G, \"range_mm\": MM}}")
    p = Policy(
        q=body["q"],
        encoder=body["encoder"],
        actions=body["actions"],
        reflex=None if reflex is None else Reflex(reflex["gain"], reflex["range_mm"]),
        variant=body["variant"],
        robot=body["robot"],
        config=body["config"],
        training=body["training"],
    )
    try:
        check(p)
    except BvqError as e:
        raise BvqError(f"{where}: {e}") from None
    return p
