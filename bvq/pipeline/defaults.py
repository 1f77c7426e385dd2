"""Where the shipped default policy lives, and the error when it is not there yet."""

from __future__ import annotations

from pathlib import Path

from bvq.errors import BvqError

DEFAULT_POLICY = Path(__file__).resolve().parents[1] / "data" / "default_policy.json"


def resolve_policy(path: str | None) -> Path:
    """``--policy``'s file, or the shipped default when the option is not given."""
    if path is not None:
        if not path:
            raise BvqError("--policy is empty: give a policy file, or leave the option out for the shipped one")
        return Path(path)
    if not DEFAULT_POLICY.is_file():
        raise BvqError(f"no --policy given and no shipped default policy at {DEFAULT_POLICY}")
    return DEFAULT_POLICY
