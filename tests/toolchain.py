"""Shared by the firmware and cluster tests: :func:`require` for tools and packages,
:func:`hil_policy` for HIL runs.

In CI (``CI=true``) a missing tool or package FAILS the test: a green CI must mean the firmware
really built and ran (and the cluster really ran). On a developer's machine the test skips and
says what is missing.
"""

from __future__ import annotations

import importlib.util
import os
import shutil

import pytest


def in_ci() -> bool:
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def require(*tools: str) -> None:
    """Fail (CI) or skip (elsewhere) unless every executable in ``tools`` is on PATH."""
    missing = [t for t in tools if shutil.which(t) is None]
    if missing:
        _missing(f"needs {', '.join(missing)} (apt-get install as in .ci/run)")


def require_file(path: str, what: str) -> None:
    """Like :func:`require` for a header or library, e.g. simavr's ``sim_avr.h``."""
    if not os.path.exists(path):
        _missing(f"needs {what} ({path}; apt-get install as in .ci/run)")


def require_module(name: str, extra: str) -> None:
    """Like :func:`require` for a Python package of one of bvq's extras, e.g. ``distributed``."""
    if importlib.util.find_spec(name) is None:
        _missing(f"needs the {name} package (pip install -e '.[{extra}]'; .ci/run installs it)")


def _missing(msg: str) -> None:
    if in_ci():
        pytest.fail(msg)
    pytest.skip(msg)


def hil_policy():
    """A seeded table that mostly drives forward, so a HIL episode moves through many states."""
    import random

    from bvq.pipeline import policy as pf

    rng = random.Random(7)
    return pf.Policy(q=[[rng.uniform(-1, 1) + (2.0 if a == 0 else 0.0) for a in range(4)] for _ in range(40)])
