"""Unit spread (bvq.sim.units): the datasheet's Sharp figures, the R and E ranges, seeded draws."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from bvq.errors import BvqError
from bvq.experiments.spread import sharps_calibrated
from bvq.pipeline import sharp
from bvq.robot import DEFAULT, from_dict
from bvq.robot.profile import Sensor
from bvq.sim import World, load_config
from bvq.sim.config import apply_overrides
from bvq.sim.realities import spread
from bvq.sim.units import RANGES, SIDED, TYP_SPAN, TYP_V80, Side, Unit, draw, interval


def test_the_nominal_unit_is_the_typical_curve_and_an_all_default_reality():
    u = Unit()
    assert u.left.gain == 1.0 and u.left.shift == 0.0
    cfg = apply_overrides(load_config("static"), {"reality": u.reality()})
    assert cfg == load_config("static")


def test_a_sides_curve_meets_its_datasheet_figures():
    s = Side(v80=0.55, span=1.65)
    assert s.gain * sharp.voltage(80.0) + s.shift == pytest.approx(0.55)
    assert s.gain * (sharp.voltage(10.0) - sharp.voltage(80.0)) == pytest.approx(1.65)
    assert TYP_V80 == 0.41 and TYP_SPAN == pytest.approx(1.89)


@pytest.mark.parametrize("kind", ["R", "E"])
def test_draws_stay_in_their_kinds_intervals(kind):
    units = draw(200, 3, kind)
    for factor in RANGES:
        vals = [getattr(s, factor) for u in units for s in (u.left, u.right)] if factor in SIDED else \
            [u.track for u in units]
        parts = interval(factor, kind)
        assert all(any(a <= v <= b for a, b in parts) for v in vals), factor
        lo, hi = RANGES[factor]
        if kind == "E":  # both tails are met
            assert min(vals) < parts[0][1] and max(vals) > parts[1][0]
        else:
            assert lo < min(vals) and max(vals) < hi


def test_draws_are_seeded_prefixes_and_valid_realities():
    a, b = draw(6, 11, "E"), draw(3, 11, "E")
    assert a[:3] == b and a != draw(6, 12, "E")
    for u in a:
        World(apply_overrides(load_config("static"), {"reality": u.reality()})).reset(0)


def test_a_factor_left_out_stays_nominal_and_the_others_do_not_move():
    full, odo = draw(4, 5, "E"), draw(4, 5, "E", ("wheel", "track"))
    for f, o in zip(full, odo):
        assert (o.left.wheel, o.right.wheel, o.track) == (f.left.wheel, f.right.wheel, f.track)
        assert o.left.v80 == TYP_V80 and o.right.motor == 0.0 and o.left.mount == 0.0


@pytest.mark.parametrize("args, msg", [((2, 0, "X"), "kind"), ((-1, 0, "E"), "n must"),
                                       ((2, 0, "E", ("tyre",)), "unknown factor")])
def test_bad_draws_are_one_line(args, msg):
    with pytest.raises(BvqError, match=msg):
        draw(*args)


def test_spread_names_each_unit_and_is_its_reality():
    robots = spread(3, 2, "R")
    units = draw(3, 2, "R")
    assert [over["reality"] for _, over in robots] == [u.reality() for u in units]
    assert robots[0][0].startswith("unit R2.1: sharp ") and len({n for n, _ in robots}) == 3


def test_the_board_believes_the_profiles_curves_and_the_sensor_follows_the_unit():
    """A unit whose Sharps read far from the typical one: the typical LUT misreads a wall, a profile
    with each unit's fitted curve (as `bvq calibrate` writes it) reads it within 2 %."""
    unit = draw(3, 0, "E")[2]
    cfg = apply_overrides(load_config("static"), {"reality": {**unit.reality(), "mount_error_left_deg": 0.0,
                                                             "mount_error_right_deg": 0.0}})
    cfg = replace(cfg, maze=replace(cfg.maze, density=0.0))
    nose = replace(DEFAULT.sensors, left=Sensor(0.0, 0.0, 0.0), right=Sensor(0.0, 0.0, 0.0))
    for prof, tol in ((DEFAULT, None), (from_dict(sharps_calibrated(DEFAULT, unit)), 0.02)):
        w = World(cfg, robot=replace(prof, sensors=replace(nose, left=replace(nose.left, curve=prof.sensors.left.curve),
                                                           right=replace(nose.right, curve=prof.sensors.right.curve))))
        w.reset(0)
        s = w.place(w.robot.radius_m + 0.3, 2.0, math.pi)
        errs = [abs(mm - 300) / 300 for mm in (s.mm_left, s.mm_right)]
        assert (max(errs) < tol) if tol else (max(errs) > 0.15)


def test_naming_every_factor_is_naming_none():
    from bvq.sim.units import FACTORS, narrowed

    assert narrowed(FACTORS) is None and narrowed(list(FACTORS)) is None
    assert narrowed(["v80", "span"]) == ("v80", "span")
