"""Fitting a Sharp unit's curve from measured points (``bvq calibrate``), and writing the fits
into a profile's text.

**Model.** ``V = a / (d + b) + c`` (d in cm) over the calibrated range, the fold-back below the
peak kept from the datasheet (:class:`bvq.pipeline.sharp.Curve`). Why this one: the GP2Y0A21's
output is close to proportional to 1/d (the datasheet plots it as a straight line in 1/d);
``b`` absorbs where the lens sits against the mount and ``c`` the level offset that is most
of the unit-to-unit spread. Three parameters fit the datasheet's typical table to 7 mV (1.3 %
in distance), and the eight default points over-determine them, so a bad point shows in the
residuals instead of bending the curve. It is fitted by least squares in volts
(``scipy.optimize.curve_fit``, from the typical unit), then judged in distance: what the LUT
would read back for each measured code.

**What a point set must be.** Both sensors, at least :data:`MIN_DISTANCES` distances each;
no code at a rail (0 or full scale: a wiring fault or a target nearer than the peak); codes
falling strictly as the distance grows (the far branch); and every point's read-back within
:data:`MAX_RESIDUAL_FRAC` of its distance (at least :data:`MIN_RESIDUAL_CM`). A fault is one
line naming the side and the point.
"""

from __future__ import annotations

import csv
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
from scipy.optimize import curve_fit

from bvq.errors import BvqError
from bvq.pipeline.sharp import PEAK_CM, TYPICAL, Curve
from bvq.pipeline.targets import Target

SIDES = ("left", "right")
#: the distances `bvq calibrate` presents by default, cm
DEFAULT_CM = (10.0, 15.0, 20.0, 30.0, 40.0, 50.0, 65.0, 80.0)
MIN_DISTANCES = 4  #: one more than the model's parameters: a residual that means something
#: the read-back bound: a point whose fitted distance is farther off than this is refused
MAX_RESIDUAL_FRAC, MIN_RESIDUAL_CM = 0.10, 1.0


@dataclass(frozen=True)
class Point:
    """One sensor at one distance: the mean raw ADC code of the frames averaged there."""

    side: str
    cm: float
    adc: float
    frames: int = 1


@dataclass(frozen=True)
class Fit:
    side: str
    curve: Curve
    points: tuple[Point, ...]
    mv: tuple[float, ...]  #: measured minus fitted output at each point, mV
    cm: tuple[float, ...]  #: the fitted curve's distance for the measured code, minus the true one

    @property
    def worst(self) -> tuple[float, float]:
        """(distance, read-back error) of the point farthest off, cm."""
        i = int(np.argmax(np.abs(self.cm)))
        return self.points[i].cm, self.cm[i]


def volts(target: Target, adc: float) -> float:
    """The input voltage of a (mean) code: the middle of its step, as the ADC truncates."""
    return (adc + 0.5) * target.vref_mv / (1 << target.adc_bits) / 1000.0


def read_csv(path: str | Path) -> list[Point]:
    """Rows ``side,cm,adc`` (a header line; more rows at one distance are averaged by :func:`fit_all`)."""
    out = []
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as e:
        raise BvqError(f"--from-csv {path}: cannot read it: {e}") from None
    if not rows or [c.strip() for c in rows[0][:3]] != ["side", "cm", "adc"]:
        raise BvqError(f"--from-csv {path}: the first line must be the header side,cm,adc")
    for n, row in enumerate(rows[1:], 2):
        if not row or not "".join(row).strip():
            continue
        try:
            side, cm, adc = (c.strip() for c in row[:3])
            p = Point(side, float(cm), float(adc), int(row[3]) if len(row) > 3 and row[3].strip() else 1)
        except ValueError:
            raise BvqError(f"--from-csv {path}: line {n}: want side,cm,adc, got {','.join(row)!r}") from None
        if side not in SIDES:
            raise BvqError(f"--from-csv {path}: line {n}: side {side!r} is not left or right")
        if not (math.isfinite(p.cm) and p.cm > 0 and math.isfinite(p.adc)):
            raise BvqError(f"--from-csv {path}: line {n}: cm must be positive and adc a number")
        out.append(p)
    return out


def csv_text(points: Iterable[Point]) -> str:
    """The points as ``--from-csv`` reads them (the resumable record of a session)."""
    lines = ["side,cm,adc,frames"] + [f"{p.side},{p.cm:g},{p.adc:.3f},{p.frames}" for p in points]
    return "\n".join(lines) + "\n"


def merged(points: Sequence[Point], side: str) -> list[Point]:
    """One point per distance of ``side``, the frame-weighted mean of its rows, nearest first."""
    by_cm: dict[float, list[Point]] = {}
    for p in points:
        if p.side == side:
            by_cm.setdefault(p.cm, []).append(p)
    out = []
    for cm in sorted(by_cm):
        ps = by_cm[cm]
        n = sum(p.frames for p in ps)
        out.append(Point(side, cm, sum(p.adc * p.frames for p in ps) / n, n))
    return out


def check(points: Sequence[Point], side: str, target: Target) -> None:
    """The faults no fit can mend, one line naming the point."""
    if not points:
        raise BvqError(f"no points for the {side} sensor: measure both")
    if len(points) < MIN_DISTANCES:
        cms = ", ".join(f"{p.cm:g}" for p in points)
        raise BvqError(f"{side}: {len(points)} distances ({cms} cm); a fit needs at least {MIN_DISTANCES}")
    for p in points:
        if p.cm < PEAK_CM:
            raise BvqError(f"{side} at {p.cm:g} cm: nearer than the {PEAK_CM:g} cm peak, on the fold-back")
        if p.adc <= 0 or p.adc >= target.adc_max:
            raise BvqError(f"{side} at {p.cm:g} cm: code {p.adc:.1f} is at the ADC's rail (0 or {target.adc_max}): "
                           "check the wiring, or the target is nearer than the peak")
    for near, far in zip(points, points[1:]):
        if far.adc >= near.adc:
            raise BvqError(f"{side} at {far.cm:g} cm: code {far.adc:.1f} is not below {near.adc:.1f} at {near.cm:g} cm:"
                           " the far branch must fall with distance (a target moved, or a reflection)")


def fit(points: Sequence[Point], side: str, target: Target) -> Fit:
    """Least squares in volts from the typical unit; refused when a point reads back too far off."""
    check(points, side, target)
    d = np.array([p.cm for p in points])
    v = np.array([volts(target, p.adc) for p in points])
    try:
        (a, b, c), _ = curve_fit(lambda x, a, b, c: a / (x + b) + c, d, v, p0=(TYPICAL.a, TYPICAL.b, TYPICAL.c),
                                 bounds=((1e-3, -PEAK_CM + 1e-3, -5.0), (1e4, 1e3, 5.0)), maxfev=20_000)
    except (RuntimeError, ValueError) as e:
        raise BvqError(f"{side}: the curve fit did not converge ({e})") from None
    curve = Curve(float(a), float(b), float(c))
    mv = tuple(float(x) for x in (v - np.array([curve.far(x) for x in d])) * 1000.0)
    back = tuple(float(curve.far_branch_distance(x) - cm) for x, cm in zip(v, d))
    f = Fit(side, curve, tuple(points), mv, back)
    for p, err in zip(points, back):
        bound = max(MIN_RESIDUAL_CM, MAX_RESIDUAL_FRAC * p.cm)
        if not abs(err) <= bound:
            raise BvqError(f"{side} at {p.cm:g} cm: the fit reads it back as {p.cm + err:.1f} cm, {abs(err):.1f} cm "
                           f"off (bound {bound:.1f} cm): re-measure that point")
    return f


def fit_all(points: Sequence[Point], target: Target) -> tuple[Fit, Fit]:
    """Both sensors' fits (the left's faults first)."""
    return tuple(fit(merged(points, s), s, target) for s in SIDES)


def with_curves(text: str, fits: Sequence[Fit]) -> str:
    """A profile's text with each fit's ``[sensors.SIDE.curve]`` table (an old one replaced);
    the rest of the file, comments included, as it was."""
    keep, skip = [], False
    heads = {f"[sensors.{f.side}.curve]" for f in fits}
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("["):
            skip = s.split("#")[0].strip() in heads
        if not skip:
            keep.append(line)
    out = "\n".join(keep).rstrip()
    for f in fits:
        at, err = f.worst
        out += (f"\n\n[sensors.{f.side}.curve]\n# bvq calibrate: V = a / (d + b) + c (d cm, V volts) over "
                f"{f.points[0].cm:g}-{f.points[-1].cm:g} cm, {len(f.points)} points; worst read-back "
                f"{err:+.2f} cm at {at:g} cm\n"
                f"a = {f.curve.a:.6g}\nb = {f.curve.b:.6g}\nc = {f.curve.c:.6g}")
    try:
        tomllib.loads(out)
    except tomllib.TOMLDecodeError as e:
        raise BvqError(f"the profile's text does not take a [sensors.*.curve] table ({e}); give it its "
                       "[sensors.left] and [sensors.right] as tables") from None
    return out.lstrip("\n") + "\n"
