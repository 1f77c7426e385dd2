"""Two LUTs through bvq verify: a profile whose Sharps each have their own unit's curve is proven
on host gcc against the reference reading each sensor through its own LUT, decisions and whole
ticks (the memory's right threshold in its own LUT); the check sees the right sensor read
through the left's table, and `bvq verify --robot` passes the shipped policy on such a profile."""

from __future__ import annotations

import pytest
from toolchain import require

from bvq.boards import get_board
from bvq.cli import main
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import DEFAULT_POLICY
from bvq.pipeline.quantize import quantize
from bvq.robot import load
from bvq.robot.curve import unit_pipeline
from bvq.verify import bitexact, runchecks
from bvq.verify.expected import Shortcut
from bvq.verify.runners import host_runner
from bvq.verify.vectors import mixed_vectors

CAL = "[sensors.left.curve]\na = 31.0\nb = 1.2\nc = 0.02\n\n[sensors.right.curve]\na = 22.0\nb = 3.0\nc = 0.15\n"


def host_rows(tmp_path, plant=None):
    policy = pf.load(DEFAULT_POLICY)
    (tmp_path / "cal.toml").write_text(CAL)
    robot = load(tmp_path / "cal.toml")
    target = get_board("arduino-mega").target
    sc = Shortcut(unit_pipeline(policy.pipeline(target), robot), quantize(policy.q).q8)
    assert sc.p.lut_right and (sc.mm != sc.mm_r).any()
    core = bitexact.render_core(policy, "arduino-mega", tmp_path, robot)
    if plant:
        f = core / plant[0]
        assert plant[1] in f.read_text()
        f.write_text(f.read_text().replace(plant[1], plant[2]))
    exe = host_runner().program(None, core, tmp_path)
    v = mixed_vectors(sc.p, sc, 20_000, 0, cross=False)
    dec = runchecks.check_decisions(sc, v, host_runner(), None, exe, tmp_path, "units")
    ticks = runchecks.check_sequences(bitexact.seq_context(policy, sc.q8, robot, target), host_runner(), None, exe,
                                      tmp_path, 20_000, 0)
    return dec, ticks


@pytest.mark.toolchain
def test_each_sensors_lut_is_bit_exact_on_host_gcc(tmp_path):
    require("gcc")
    dec, ticks = host_rows(tmp_path)
    assert dec.vectors > 20_000 and dec.mismatches == 0, dec.note
    assert ticks.vectors >= 20_000 and ticks.mismatches == 0, ticks.note


@pytest.mark.toolchain
@pytest.mark.parametrize("plant", [("bvq_policy.c", "bvq_mm_r(adc_r)", "bvq_mm(adc_r)"),
                                   ("bvq_tick.h", ">= BVQ_MEM_NEAR_ADC_R", ">= BVQ_MEM_NEAR_ADC")],
                         ids=["decide", "memory"])
def test_the_check_sees_the_right_sensor_read_through_the_lefts_lut(tmp_path, plant):
    require("gcc")
    dec, ticks = host_rows(tmp_path, plant)
    assert (dec if plant[0] == "bvq_policy.c" else ticks).mismatches > 0


@pytest.mark.toolchain
def test_bvq_verify_robot_passes_the_shipped_policy_on_a_calibrated_profile(runner, tmp_path):
    require("gcc")
    (tmp_path / "cal.toml").write_text(CAL)
    r = runner.invoke(main, ["verify", "--robot", str(tmp_path / "cal.toml"), "--quick", "--no-firmware"])
    assert r.exit_code == 0, r.output
    assert "host gcc, boundaries + random" in r.output and " FAIL" not in r.output
