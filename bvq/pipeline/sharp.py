"""Sharp GP2Y0A21YK0F output voltage versus distance (typical unit, datasheet table).

The far branch (7-150 cm) interpolates the datasheet table linearly in 1/d, which is the
shape of the sensor (V ~ a/d + b). Below the 7 cm peak the output folds back linearly towards
``V_AT_ZERO``, so a very close object reads like a far one: the ambiguity a real robot has.
Beyond 80 cm the output decays smoothly to ``V_FLOOR`` (nothing in range).
This float model is used only off the decision path: by the simulator to make a voltage,
and by the LUT builder to invert the far branch.

A unit of its own (:class:`Curve`, fitted by ``bvq calibrate``) replaces the far branch by
``V = a / (d + b) + c``; its fold-back below the peak is the datasheet's, as above.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

#: Datasheet table (cm, V), typical unit.
DATASHEET_CM = (10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0)
DATASHEET_V = (2.3, 1.65, 1.3, 1.07, 0.92, 0.73, 0.60, 0.52, 0.46, 0.41)

PEAK_CM = 7.0  #: distance of the output maximum (datasheet chart: 6-7 cm)
PEAK_V = 3.15  #: output at the peak
V_AT_ZERO = 0.6  #: output with the object touching the lens (fold-back end point)
V_FLOOR = 0.30  #: output with nothing in range
UPDATE_PERIOD_S = 0.0383  #: mean time between new readings
UPDATE_JITTER_S = 0.0096  #: +- spread of that period

# Far-branch knots in (1/d, V), from the peak out to 80 cm, increasing in 1/d.
_KNOTS_CM = (PEAK_CM,) + DATASHEET_CM
_KNOTS_V = (PEAK_V,) + DATASHEET_V
_INV = [1.0 / d for d in reversed(_KNOTS_CM)]
_INV_V = list(reversed(_KNOTS_V))


def voltage(distance_cm: float) -> float:
    """Output voltage of a typical unit for an object at ``distance_cm`` (>= 0)."""
    d = max(0.0, distance_cm)
    if d < PEAK_CM:
        return V_AT_ZERO + (PEAK_V - V_AT_ZERO) * d / PEAK_CM
    if d > DATASHEET_CM[-1]:
        return V_FLOOR + (DATASHEET_V[-1] - V_FLOOR) * DATASHEET_CM[-1] / d
    x = 1.0 / d
    i = min(max(bisect.bisect_left(_INV, x), 1), len(_INV) - 1)
    x0, x1, v0, v1 = _INV[i - 1], _INV[i], _INV_V[i - 1], _INV_V[i]
    return v0 + (v1 - v0) * (x - x0) / (x1 - x0)


def far_branch_distance(volts: float) -> float:
    """Distance (cm) on the far branch that gives ``volts``: what a microcontroller LUT reports.

    Voltages above the peak clamp to the peak distance; below the 80 cm output they follow the
    decay beyond 80 cm, and at or under ``V_FLOOR`` the distance is infinite.
    """
    if volts >= PEAK_V:
        return PEAK_CM
    if volts <= V_FLOOR:
        return float("inf")
    if volts < DATASHEET_V[-1]:
        return DATASHEET_CM[-1] * (DATASHEET_V[-1] - V_FLOOR) / (volts - V_FLOOR)
    i = min(max(bisect.bisect_left(_INV_V, volts), 1), len(_INV_V) - 1)
    v0, v1, x0, x1 = _INV_V[i - 1], _INV_V[i], _INV[i - 1], _INV[i]
    return 1.0 / (x0 + (x1 - x0) * (volts - v0) / (v1 - v0))


@dataclass(frozen=True)
class Curve:
    """One unit's far branch, ``V = a / (d + b) + c`` (d in cm, V in volts): the sensor's 1/d
    shape with a gain ``a``, a distance offset ``b`` and a level ``c``. Three numbers are what
    10-80 cm of a unit's readings pin down (the typical table fits to 7 mV, 1.3 % in distance:
    :data:`TYPICAL`); below ``PEAK_CM`` the output folds back linearly to ``V_AT_ZERO``."""

    a: float
    b: float
    c: float

    def far(self, distance_cm: float) -> float:
        return self.a / (distance_cm + self.b) + self.c

    def voltage(self, distance_cm: float) -> float:
        """Output for an object at ``distance_cm`` (>= 0), the fold-back included."""
        d = max(0.0, distance_cm)
        if d < PEAK_CM:
            return V_AT_ZERO + (self.far(PEAK_CM) - V_AT_ZERO) * d / PEAK_CM
        return self.far(d)

    def far_branch_distance(self, volts: float) -> float:
        """Distance (cm) on the far branch that gives ``volts``: the peak's above it, infinite at
        or below the level ``c`` the curve tends to."""
        if volts >= self.far(PEAK_CM):
            return PEAK_CM
        if volts <= self.c:
            return math.inf
        return self.a / (volts - self.c) - self.b


#: the datasheet's typical table fitted by the unit model (scipy curve_fit over 10-80 cm)
TYPICAL = Curve(26.664, 2.0638, 0.08913)
