"""A study plan's tables and its ``[quick]`` table (the smoke run's overrides), read one way for
every study (:mod:`bvq.experiments.geometry`, :mod:`bvq.experiments.adapt`)."""

from __future__ import annotations

from bvq.errors import BvqError
from bvq.settings import apply, check_ranges


def load_study(default, data: dict, quick: bool, where: str, quick_default: dict, validate):
    """A study's plan (``default`` with the file's tables, ranges checked, then ``validate``) or,
    with ``quick``, that plan with its ``[quick]`` table (or ``quick_default``); the ``[quick]``
    table is checked even when not used, so a typo shows at once."""
    quick_data = data.pop("quick", {})
    if not isinstance(quick_data, dict):
        raise BvqError(f"{where}: quick must be a [table]")
    plan = validate(check_ranges(apply(default, data, where), where))
    quick_plan = validate(check_ranges(apply(plan, quick_data or quick_default, where, "quick."), where))
    return quick_plan if quick else plan
