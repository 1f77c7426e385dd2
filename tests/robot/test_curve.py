"""A Sharp unit's curve in the profile: checked by `bvq robot check` in one line, left out of the
geometry hash (a policy exports with the calibrated profile untrained), and each sensor read
through its own unit's LUT by the reference."""

from __future__ import annotations

import pytest
from helpers import one_line_error

from bvq.boards import target_of
from bvq.cli import main
from bvq.pipeline import reference as ref
from bvq.pipeline import sharp
from bvq.pipeline.lut import MAX_MM, MIN_MM, build_lut
from bvq.pipeline.spec import build_pipeline, with_units
from bvq.robot import DEFAULT, load
from bvq.robot.curve import unit_pipeline, units
from bvq.settings import to_dict

LEFT, RIGHT = sharp.Curve(31.0, 1.2, 0.02), sharp.Curve(22.0, 3.0, 0.15)


def profile(tmp_path, left="a = 31.0\nb = 1.2\nc = 0.02\n", right="a = 22.0\nb = 3.0\nc = 0.15\n"):
    p = tmp_path / "cal.toml"
    p.write_text(f"[sensors.left.curve]\n{left}\n[sensors.right.curve]\n{right}")
    return p


def test_a_curve_changes_no_hash_of_a_table_and_an_uncalibrated_profile_hashes_as_before(tmp_path):
    cal = load(profile(tmp_path))
    assert units(cal.sensors) == (LEFT, RIGHT)
    assert cal.geometry_sha == DEFAULT.geometry_sha  # a policy trained for the shipped robot runs it
    assert cal.sha != DEFAULT.sha
    assert "curve" not in to_dict(DEFAULT)["sensors"]["left"]  # records and caches of old profiles unchanged
    assert DEFAULT.geometry_sha.startswith("b235679a7cea0caa") and DEFAULT.sha.startswith("c3656dd037a63584")


def test_each_sensor_reads_through_its_own_units_lut(tmp_path):
    t = target_of("arduino-mega")
    base = build_pipeline(target=t)
    assert unit_pipeline(base, DEFAULT) is base
    p = unit_pipeline(base, load(profile(tmp_path)))
    assert p.lut == build_lut(t, LEFT) and p.lut_right == build_lut(t, RIGHT)
    assert with_units(base, LEFT, LEFT).lut_right == ()  # one table when both units read alike
    for cm in (12, 25, 45, 70):  # each LUT inverts its own unit (to its knots' interpolation)
        for right, unit in ((False, LEFT), (True, RIGHT)):
            mm = ref.adc_to_mm(p, t.adc_code(unit.voltage(cm)), right)
            assert abs(mm - 10 * cm) <= 0.05 * 10 * cm, (cm, right, mm)
    code = t.adc_code(RIGHT.voltage(30))
    assert ref.decide(p, [[0]] * p.n_states, code, code, 0).mm_right == ref.adc_to_mm(p, code, True)
    assert all(MIN_MM <= x <= MAX_MM for x in p.lut_right)


@pytest.mark.parametrize("curve, msg", [
    ("a = -3\nb = 1\nc = 0.1\n", "sensors.left.curve.a (-3) must be positive: its LUT would rise with the ADC code"),
    ("a = 30\nb = -8\nc = 0.1\n", "sensors.left.curve.b (-8) puts the curve's pole at 8 cm"),
    ("a = 60\nb = 1\nc = 0.1\n", "sensors.left.curve reads 5.55 V at 10 cm, past the arduino-mega ADC's 5 V full scale"),
    ("a = 10\nb = 1\nc = -0.5\n", "sensors.left.curve reads -0.38 V at 80 cm, below the ADC's 0 V"),
    ("a = 30\nb = 1\n", "sensors.left.curve needs a, b and c (V = a / (d + b) + c, d in cm); c missing"),
    ("a = 30\nb = 1\nc = 0.1\nd = 2\n", "sensors.left.curve.d is not a known setting (known: a, b, c)"),
    ("a = nan\nb = 1\nc = 0.1\n", "sensors.left.curve.a must be a finite number"),
    ("a = \"x\"\nb = 1\nc = 0.1\n", "sensors.left.curve.a must be a number, got str"),
])
def test_robot_check_refuses_a_curve_whose_lut_would_rise_or_leave_the_adc(runner, tmp_path, curve, msg):
    r = runner.invoke(main, ["robot", "check", str(profile(tmp_path, left=curve))])
    assert msg in one_line_error(r)


def test_the_adc_range_is_the_profiles_boards(runner, tmp_path):
    """A unit at 2.9 V at 10 cm fits the Mega's 5 V, not the Blue Pill's 3.3 V... but 3.4 V does not."""
    p = profile(tmp_path, left="a = 38.0\nb = 1.0\nc = 0.0\n")
    assert runner.invoke(main, ["robot", "check", str(p)]).exit_code == 0
    p.write_text(p.read_text() + '\n[board]\nname = "stm32f103"\n')
    assert "past the stm32f103 ADC's 3.3 V full scale" in one_line_error(runner.invoke(main, ["robot", "check", str(p)]))


def test_the_typical_fit_is_the_datasheets_table():
    """The unit model's fit of the typical table: 7 mV, 1.3 % in distance (sharp.TYPICAL's docstring)."""
    for cm, v in zip(sharp.DATASHEET_CM, sharp.DATASHEET_V):
        assert abs(sharp.TYPICAL.far(cm) - v) < 0.0071
        assert abs(sharp.TYPICAL.far_branch_distance(v) - cm) < 0.013 * cm
    assert sharp.TYPICAL.voltage(0) == sharp.V_AT_ZERO and sharp.TYPICAL.voltage(3.5) < sharp.TYPICAL.far(7)
    assert sharp.TYPICAL.far_branch_distance(0.05) == float("inf")


def test_the_simulated_q_bv_reads_each_sharp_as_the_calibrated_firmware_does(tmp_path, monkeypatch):
    """The int8 Q-BV of the simulator, `bvq evaluate` and the HIL twin decide through the
    profile's unit LUTs, as `bvq export --robot` builds them; reading the typical LUT instead
    made the spread study's calibrated arms measure nothing (they equalled the uncalibrated)."""
    from bvq.controllers.qbv import QBV
    from bvq.experiments.evaluate import evaluate_policy
    from bvq.experiments.registry import controller_in_world, make_controller
    from bvq.pipeline import policy as pf
    from bvq.pipeline.defaults import DEFAULT_POLICY
    from bvq.sim.config import load_config

    pol, cal = pf.load(DEFAULT_POLICY), load(profile(tmp_path))
    want = unit_pipeline(pol.pipeline(target_of(cal.board.name)), cal).luts
    assert want != pol.pipeline(target_of(cal.board.name)).luts
    for name in ("qbv_int8", "qbv_float"):
        assert make_controller(name, pol, cal).pipeline.luts == want
    ctrl, world = controller_in_world("qbv_int8", pol, load_config("static"), cal)
    assert world.pipeline.luts == ctrl.pipeline.luts == want
    code = 300
    sensing = world.reset(1, 1)._replace(adc_left=code, adc_right=code)
    ctrl.reset(world)
    ctrl.act(world, sensing)
    assert (ctrl.last.mm_left, ctrl.last.mm_right) == (ref.adc_to_mm(ctrl.pipeline, code, False),
                                                      ref.adc_to_mm(ctrl.pipeline, code, True))
    assert ctrl.last.mm_left != ctrl.last.mm_right  # the two units read one code apart
    seen = []
    real = QBV.from_policy

    def spy(*a, **k):
        seen.append(q := real(*a, **k))
        return q

    monkeypatch.setattr(QBV, "from_policy", spy)
    evaluate_policy(pol, load_config("static"), 2, True, 0, robot=cal)
    assert [q.pipeline.luts for q in seen] == [want]
