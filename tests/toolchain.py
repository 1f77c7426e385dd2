"""Shared by the firmware tests: :func:`require` for tools, :func:`hil_policy` for HIL runs.

In CI (``CI=true``) a missing tool FAILS the test: a green CI must mean the firmware really
built and ran. On a developer's machine the test skips and says which tool is missing.
"""

from __future__ import annotations

import os
import shutil

import pytest


def in_ci() -> bool:
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def require(*tools: str) -> None:
    """Fail (CI) or skip (elsewhere) unless every executable in ``tools`` is on PATH."""
    missing = [t for t in tools if shutil.which(t) is None]
    if not missing:
        return
    msg = f"needs {', '.join(missing)} (apt-get install as in .ci/run)"
    if in_ci():
        pytest.fail(msg)
    pytest.skip(msg)


def require_file(path: str, what: str) -> None:
    """Like :func:`require` for a header or library, e.g. simavr's ``sim_avr.h``."""
    if os.path.exists(path):
        return
    msg = f"needs {what} ({path}; apt-get install as in .ci/run)"
    if in_ci():
        pytest.fail(msg)
    pytest.skip(msg)


def hil_policy():
    """A seeded table that mostly drives forward, so a HIL episode moves through many states."""
    import random

    from bvq.pipeline import policy as pf

    rng = random.Random(7)
    return pf.Policy(q=[[rng.uniform(-1, 1) + (2.0 if a == 0 else 0.0) for a in range(4)] for _ in range(40)])
