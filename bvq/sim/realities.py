"""Pseudo-realities: the simulated robot where it differs from its profile, and sets of such
robots for a study of what the profile's errors cost.

The profile is what the board believes; ``SimConfig.reality`` (:class:`~bvq.sim.config.RealityConfig`)
is how the simulated robot truly is. :func:`true_sensors` gives the sensors' true geometry for
the simulated body; :func:`spread` draws named ``[reality]`` overrides from the unit spread
(:mod:`bvq.sim.units`: the datasheets' Sharps, motors, wheels, track and mounts), and
:func:`perturbed` the online study's hand-named and drawn robots (it predates the unit spread
and stays as that study ran), both reproducibly, for :func:`~bvq.sim.config.apply_overrides`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from bvq.errors import BvqError
from bvq.sim.config import SimConfig, apply_overrides
from bvq.sim.units import draw

#: the largest ``harsh`` whose draws all stay inside RealityConfig's ranges
MAX_HARSH = 3.0
#: share of the random robots that also get a slippery floor
SLIPPERY_SHARE = 1.0 / 3.0


def true_sensors(robot, reality):
    """``robot`` with each sensor turned about the body's centre by its mount error (mount and
    look angle alike): the geometry the rays are cast from, never what the board is told."""
    el, er = reality.mount_error_left_deg, reality.mount_error_right_deg
    if not (el or er):
        return robot
    s = robot.sensors

    def turn(head, err):
        return replace(head, mount_deg=head.mount_deg + err, look_deg=head.look_deg + err)

    return replace(robot, sensors=replace(s, left=turn(s.left, el), right=turn(s.right, er)))


def _named(harsh: float) -> list[tuple[str, dict]]:
    """The hand-named single-factor robots: one error each, so a study can tell them apart."""
    m, v, d = 15.0 * harsh, 0.15 * harsh, 5.0 * harsh
    return [
        (f"left motor {-m:+g} %", {"motor_gain_left": round(1.0 - m / 100.0, 4)}),
        (f"sharp {v:+g} V both", {"sharp_shift_left_v": round(v, 4), "sharp_shift_right_v": round(v, 4)}),
        (f"sharp {-v:+g} V left", {"sharp_shift_left_v": round(-v, 4)}),
        (f"mount {d:+g} deg left", {"mount_error_left_deg": round(d, 2)}),
        ("slippery floor x0.3", {"floor_friction_scale": 0.3}),  # a start slips below 0.35
    ]


def _drawn(rng: np.random.Generator, k: int, harsh: float) -> tuple[str, dict]:
    """One robot with every error at once: both Sharps shifted, one motor off by 10-15 %, both
    mounts turned, and for some a floor with 0.5-1 times the grip (not scaled by ``harsh``)."""
    sl, sr = (round(float(x), 4) for x in rng.uniform(-0.15, 0.15, 2) * harsh)
    side = ("left", "right")[int(rng.integers(2))]
    gain = round(1.0 + float(rng.choice((-1.0, 1.0)) * rng.uniform(0.10, 0.15)) * harsh, 4)
    ml, mr = (round(float(x), 2) for x in rng.uniform(-5.0, 5.0, 2) * harsh)
    slippery, grip = bool(rng.random() < SLIPPERY_SHARE), round(float(rng.uniform(0.5, 1.0)), 3)
    over = {"sharp_shift_left_v": sl, "sharp_shift_right_v": sr, f"motor_gain_{side}": gain,
            "mount_error_left_deg": ml, "mount_error_right_deg": mr}
    name = (f"random {k}: sharp {sl:+.2f}/{sr:+.2f} V, {side} motor {100 * (gain - 1):+.0f} %, "
            f"mount {ml:+.1f}/{mr:+.1f} deg")
    if slippery:
        over["floor_friction_scale"] = grip
        name += f", floor x{grip:.2f}"
    return name, over


def perturbed(n: int, seed: int, harsh: float = 1.0) -> list[tuple[str, dict]]:
    """``n`` named robots as TOML-shaped overrides ``{"reality": {...}}``: the hand-named
    single-factor ones first, then robots drawn from ``seed`` (the first ``k`` of a longer list
    are the same). ``harsh`` scales every error but the floor's; each override is validated."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise BvqError(f"realities: n must be a whole number >= 0, got {n!r}")
    if not 0.0 <= harsh <= MAX_HARSH:
        raise BvqError(f"realities: harsh must be within [0, {MAX_HARSH:g}], got {harsh!r}")
    out = _named(harsh)[:n]
    rng = np.random.default_rng(seed)
    out += [_drawn(rng, k + 1, harsh) for k in range(n - len(out))]
    robots = [(name, {"reality": over}) for name, over in out]
    for _, over in robots:
        apply_overrides(SimConfig(), over)
    return robots


def spread(n: int, seed: int, kind: str = "E", factors: tuple[str, ...] | None = None) -> list[tuple[str, dict]]:
    """``n`` units of the spread's ``kind`` (R: the training range, E: the testing range) as named
    TOML-shaped overrides ``{"reality": {...}}``, each validated; ``factors``: those drawn (all)."""
    units = draw(n, seed, kind) if factors is None else draw(n, seed, kind, factors)
    robots = [(f"unit {kind}{seed}.{k + 1}: {u.describe()}", {"reality": u.reality()}) for k, u in enumerate(units)]
    for _, over in robots:
        apply_overrides(SimConfig(), over)
    return robots
