"""The grid the classical BV's gains are tuned over for one robot (``bvq train``'s fit runs it
on validation layouts: :mod:`bvq.experiments.fit`).

A learned controller is judged against the best classical BV its robot can have, not against
gains tuned for ours: the shipped gains (0.8 / 1.8 / 0.1 / 600 mm) were found on the shipped
±15° pair, and a ±30° pair or a small fast chassis stalls with them in the crossed inhibition's
equilibrium (issue 21). The grid reaches down to 0.8 for the inhibition and 300 mm for the
range, and holds the shipped gains as one of its points, so a tuned BV is never worse on
validation than the shipped one.
"""

from __future__ import annotations

import itertools

from bvq.controllers.classical_bv import BVGains

#: the search (54 sets): base duty, crossed inhibition, goal bias, the range inhibition starts at
GRID = {"base": (0.6, 0.8), "k_inh": (0.8, 1.2, 1.8), "k_goal": (0.1, 0.2, 0.35), "range_mm": (300, 450, 600)}


def points(grid: dict = GRID) -> list[BVGains]:
    """Every combination of the grid's values, in a fixed order."""
    keys = ("base", "k_inh", "k_goal", "range_mm")
    return [BVGains(**dict(zip(keys, v))) for v in itertools.product(*(grid[k] for k in keys))]
