"""Unit spread: a robot's true hardware (its *unit*) drawn from the spread its parts have, and the
``[reality]`` that makes the simulated robot that unit while the board believes its profile.

A :class:`Unit` holds, per side, the Sharp's output at 80 cm and its 80-to-10 cm span, the
motor's gain, the wheel's size error and the mount error, and the track's error. The Sharp
figures are the GP2Y0A21YK0F datasheet's (output at 80 cm 0.25 / 0.4 / 0.55 V min / typ / max;
output change from 80 to 10 cm 1.65 / 1.9 / 2.15 V); a unit's curve is the typical one scaled
and shifted to meet them, ``V = g * V_typ(d) + o``, which keeps the calibration's curve model
``V = a / (d + b) + c`` (it becomes ``g a / (d + b) + g c + o``: the output level and the
slope, with ``b``, the shape, the typical unit's). The other ranges are
docs/simulation.md's ("Unit spread"), each with its source.

Ranges follow the sunblaze rl-generalization convention (Packer et al. 2018, "Assessing
Generalization in Deep Reinforcement Learning"): **R** draws every factor uniformly from the
central half of its range (what ``bvq train --randomize`` trains on), **E** from the outer
parts of the full range, outside R on either side (what it is tested on); **D** is the nominal
robot. :func:`draw` is seeded: the same seed and kind give the same units.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from bvq.errors import BvqError
from bvq.pipeline import sharp

#: the typical table's output at 80 cm and its change from 80 to 10 cm (DATASHEET_V)
TYP_V80 = sharp.DATASHEET_V[-1]
TYP_SPAN = sharp.DATASHEET_V[0] - sharp.DATASHEET_V[-1]
#: factor -> (low, high) of the full range; docs/simulation.md gives each one's source
RANGES = {
    "v80": (0.25, 0.55),  # V at 80 cm, datasheet min / max
    "span": (1.65, 2.15),  # V from 80 to 10 cm, datasheet min / max
    "motor": (-0.10, 0.10),  # a motor's top speed over the profile's, minus 1
    "wheel": (-0.03, 0.03),  # a wheel's true radius over the profile's, minus 1
    "track": (-0.05, 0.05),  # the true track over the profile's, minus 1
    "mount": (-5.0, 5.0),  # degrees a sensor sits turned from its profile's angles
}
#: every factor, in RANGES's order: what a unit varies unless told fewer
FACTORS = tuple(RANGES)
#: the factors each side has (the track is the robot's)
SIDED = ("v80", "span", "motor", "wheel", "mount")
#: every factor's nominal value (the profile's unit: the typical Sharp, no errors)
NOMINAL = {"v80": TYP_V80, "span": TYP_SPAN, "motor": 0.0, "wheel": 0.0, "track": 0.0, "mount": 0.0}
#: the share of each range (about its middle) that R draws from; E draws from the rest
R_SHARE = 0.5
KINDS = ("D", "R", "E")


@dataclass(frozen=True)
class Side:
    """One side's parts: its Sharp, its motor, its wheel and its sensor's mount."""

    v80: float = TYP_V80  #: the Sharp's output at 80 cm (V)
    span: float = TYP_SPAN  #: its output change from 80 to 10 cm (V)
    motor: float = 0.0  #: the motor's top speed over the profile's, minus 1
    wheel: float = 0.0  #: the wheel's true radius over the profile's, minus 1
    mount: float = 0.0  #: degrees the sensor is turned from its profile's mount and look

    @property
    def gain(self) -> float:
        """The Sharp's output over the typical unit's (its slope)."""
        return self.span / TYP_SPAN

    @property
    def shift(self) -> float:
        """Volts added to the scaled typical output (its level)."""
        return self.v80 - self.gain * TYP_V80


@dataclass(frozen=True)
class Unit:
    """A robot's true hardware: both sides' parts and the track's error."""

    left: Side = Side()  # a frozen dataclass: a shared default is safe
    right: Side = Side()
    track: float = 0.0  #: the true track over the profile's, minus 1

    def reality(self) -> dict:
        """The ``[reality]`` table that makes the simulated robot this unit (TOML-shaped)."""
        out = {"track_scale": round(self.track, 6)}
        for name, s in (("left", self.left), ("right", self.right)):
            out |= {f"sharp_gain_{name}": round(s.gain, 6), f"sharp_shift_{name}_v": round(s.shift, 6),
                    f"motor_gain_{name}": round(1.0 + s.motor, 6), f"wheel_scale_{name}": round(s.wheel, 6),
                    f"mount_error_{name}_deg": round(s.mount, 4)}
        return out

    def describe(self) -> str:
        """One line for a report: each side's Sharp, motor and wheel, the track and the mounts."""
        lt, rt = self.left, self.right
        return (f"sharp {lt.v80:.2f}/{rt.v80:.2f} V at 80 cm, span {lt.span:.2f}/{rt.span:.2f} V, "
                f"motor {100 * lt.motor:+.1f}/{100 * rt.motor:+.1f} %, wheel {100 * lt.wheel:+.2f}/"
                f"{100 * rt.wheel:+.2f} %, track {100 * self.track:+.2f} %, mount {lt.mount:+.1f}/{rt.mount:+.1f} deg")

    def as_dict(self) -> dict:
        return asdict(self)


def interval(factor: str, kind: str) -> list[tuple[float, float]]:
    """The intervals ``kind`` draws ``factor`` from: R one about the middle, E the two outside it."""
    lo, hi = RANGES[factor]
    mid, half = (lo + hi) / 2.0, (hi - lo) / 2.0 * R_SHARE
    if kind == "R":
        return [(mid - half, mid + half)]
    return [(lo, mid - half), (mid + half, hi)]


def _value(rng: np.random.Generator, factor: str, kind: str) -> float:
    parts = interval(factor, kind)
    widths = [b - a for a, b in parts]
    k = int(rng.random() * sum(widths) >= widths[0]) if len(parts) > 1 else 0
    a, b = parts[k]
    return float(rng.uniform(a, b))


def narrowed(factors) -> tuple[str, ...] | None:
    """``factors`` as a tuple, or None when it names every factor: what a record or a cache key
    keeps, so that naming them all is the same as naming none."""
    f = tuple(factors)
    return None if f == FACTORS else f


def draw(n: int, seed: int, kind: str = "E", factors: tuple[str, ...] = FACTORS) -> list[Unit]:
    """``n`` units of ``kind`` (D: nominal; R: training range; E: testing range) from ``seed``; the
    factors not in ``factors`` stay nominal. The first ``k`` of a longer list are the same units."""
    if kind not in KINDS:
        raise BvqError(f"units: kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if unknown := [f for f in factors if f not in RANGES]:
        raise BvqError(f"units: unknown factor {unknown[0]!r} (known: {', '.join(RANGES)})")
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise BvqError(f"units: n must be a whole number >= 0, got {n!r}")
    if kind == "D":
        return [Unit()] * n
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):  # every factor is drawn, used or not, so leaving one out never shifts the others
        sides = []
        for _side in range(2):
            v = {f: _value(rng, f, kind) for f in SIDED}
            sides.append(Side(**{f: (v[f] if f in factors else NOMINAL[f]) for f in SIDED}))
        track = _value(rng, "track", kind)
        out.append(Unit(sides[0], sides[1], track if "track" in factors else 0.0))
    return out
