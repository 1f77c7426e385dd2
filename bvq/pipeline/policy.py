"""The versioned policy file: float Q-table, pipeline names, config, training metadata, checksum.

JSON, written atomically, with a SHA-256 over the canonical body so a corrupt or edited file
is refused. No wall-clock data goes in, so the same training seed writes the same bytes.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bvq import atomic
from bvq.errors import BvqError
from bvq.pipeline.actions import Reflex
from bvq.pipeline.spec import Pipeline, build_pipeline
from bvq.pipeline.targets import Target

FORMAT = "bvq-policy"
VERSION = 1


@dataclass
class Policy:
    q: list[list[float]]  #: n_states x n_actions, float
    encoder: str = "paper"
    actions: str = "paper"
    reflex: Reflex | None = None
    variant: str = "paper"
    config: dict[str, Any] = field(default_factory=dict)  #: simulator/training config used
    training: dict[str, Any] = field(default_factory=dict)  #: seed, episodes, results

    def pipeline(self, target: str | Target = "arduino-mega") -> Pipeline:
        return build_pipeline(self.encoder, self.actions, self.reflex, target)

    @property
    def decision_ticks(self) -> int:
        """Control ticks per decision (1: the table decides every tick)."""
        return int(self.training.get("decision_ticks", 1)) if isinstance(self.training, dict) else 1

    @property
    def tick_s(self) -> float | None:
        """The control tick the table was trained at (None: a file without a config)."""
        sim = self.config.get("sim") if isinstance(self.config, dict) else None
        dt = sim.get("dt_s") if isinstance(sim, dict) else None
        return float(dt) if isinstance(dt, (int, float)) and not isinstance(dt, bool) else None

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
    """Shape and value checks shared by save and load."""
    pipe = p.pipeline()
    if len(p.q) != pipe.n_states or any(len(r) != pipe.n_actions for r in p.q):
        raise BvqError(
            f"policy Q-table is not {pipe.n_states}x{pipe.n_actions} as encoder {p.encoder!r} "
            f"and action set {p.actions!r} need"
        )
    for s, row in enumerate(p.q):
        for a, v in enumerate(row):
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise BvqError(f"policy Q-table has a non-finite value at state {s}, action {a}")


def load(path: str | Path) -> Policy:
    path = Path(path)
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
    if not isinstance(body, dict) or body.get("format") != FORMAT:
        raise BvqError(f"{where}: not a bvq policy file")
    if body.get("version") != VERSION:
        raise BvqError(f"{where}: policy file version {body.get('version')!r}, this bvq reads version {VERSION}")
    want = body.pop("sha256", None)
    try:
        got = _digest(body)
    except ValueError:
        raise BvqError(f"{where}: policy Q-table has a non-finite value") from None
    if want != got:
        raise BvqError(f"{where}: checksum mismatch (the file was edited or damaged)")
    try:
        reflex = body["reflex"]
        p = Policy(
            q=body["q"],
            encoder=body["encoder"],
            actions=body["actions"],
            reflex=None if reflex is None else Reflex(float(reflex["gain"]), int(reflex["range_mm"])),
            variant=body["variant"],
            config=body["config"],
            training=body["training"],
        )
    except (KeyError, TypeError, ValueError) as e:
        raise BvqError(f"{where}: policy file is missing or mangles field {e}") from None
    if not isinstance(p.q, list) or not all(isinstance(r, list) for r in p.q):
        raise BvqError(f"{where}: policy Q-table is not a list of rows")
    check(p)
    return p
