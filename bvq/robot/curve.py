"""A Sharp unit's own curve in the robot profile (``[sensors.left.curve]``, written by ``bvq
calibrate``): what it must be for the LUT built from it to read distances, and the pipeline that
reads each sensor through its own unit's LUT.

A curve changes no learned table: the table is indexed by distances, which the LUT now reads
right for that unit, so it is left out of the geometry hash (:meth:`RobotProfile.geometry`).
"""

from __future__ import annotations

import math
from typing import Mapping

from bvq.errors import BvqError
from bvq.pipeline.sharp import PEAK_CM, Curve
from bvq.pipeline.spec import Pipeline, with_units
from bvq.pipeline.targets import Target

KEYS = ("a", "b", "c")
#: the range a calibration measures; the curve must stay inside the ADC's over it
NEAR_CM, FAR_CM = 10.0, 80.0


def checked(where: str, table: Mapping[str, float], target: Target) -> Curve | None:
    """The curve a profile's table gives (None when it is empty), or one line naming the fault:
    a LUT built from it must fall with the ADC code and stay inside ``target``'s ADC range."""
    if not table:
        return None
    for k in table:
        if k not in KEYS:
            raise BvqError(f"{where}.{k} is not a known setting (known: {', '.join(KEYS)})")
    if missing := [k for k in KEYS if k not in table]:
        raise BvqError(f"{where} needs a, b and c (V = a / (d + b) + c, d in cm); {', '.join(missing)} missing")
    for k in KEYS:
        if not math.isfinite(table[k]):
            raise BvqError(f"{where}.{k} must be a finite number, got {table[k]!r}")
    c = Curve(*(table[k] for k in KEYS))
    if c.a <= 0:
        raise BvqError(f"{where}.a ({c.a:g}) must be positive: its LUT would rise with the ADC code")
    if c.b <= -PEAK_CM:
        raise BvqError(f"{where}.b ({c.b:g}) puts the curve's pole at {-c.b:g} cm, inside the sensor's range "
                       f"(from {PEAK_CM:g} cm)")
    full = target.vref_mv / 1000.0
    near, far = c.voltage(NEAR_CM), c.voltage(FAR_CM)
    if near >= full:
        raise BvqError(f"{where} reads {near:.2f} V at {NEAR_CM:g} cm, past the {target.name} ADC's {full:g} V "
                       "full scale: its LUT cannot tell the near readings apart")
    if far <= 0:
        raise BvqError(f"{where} reads {far:.2f} V at {FAR_CM:g} cm, below the ADC's 0 V: its LUT cannot tell "
                       "the far readings apart")
    return c


def units(sensors) -> tuple[Curve | None, Curve | None]:
    """(left, right): each sensor's unit curve from a profile's ``sensors`` (None: the typical unit)."""
    return tuple(Curve(*(s.curve[k] for k in KEYS)) if s.curve else None for s in (sensors.left, sensors.right))


def unit_pipeline(p: Pipeline, robot) -> Pipeline:
    """``p`` reading each of ``robot``'s Sharps through its own unit's LUT (unchanged without curves)."""
    left, right = units(robot.sensors)
    if left is None and right is None:
        return p
    return with_units(p, left, right)
