"""Where the shipped default policy lives, and the error when it is not there yet."""

from __future__ import annotations

from pathlib import Path

from bvq.errors import BvqError

DEFAULT_POLICY = Path(__file__).resolve().parents[1] / "data" / "default_policy.json"


def resolve_policy(path: str | None) -> Path:
    if path:
        return Path(path)
    if not DEFAULT_POLICY.is_file():
        raise BvqError(f"no --policy given and no shipped default policy at {DEFAULT_POLICY}")
    return DEFAULT_POLICY
