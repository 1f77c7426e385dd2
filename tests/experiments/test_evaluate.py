"""Controllers behind ``bvq evaluate`` and the command itself on a few unseen layouts."""

from __future__ import annotations

import json

from click.testing import CliRunner

from bvq.boards import target_of
from bvq.cli import main
from bvq.controllers.classical_bv import ClassicalBV
from bvq.controllers.qbv import QBV
from bvq.pipeline import policy as pf
from bvq.pipeline import reference
from bvq.pipeline.actions import Reflex
from bvq.pipeline.spec import build_pipeline
from bvq.sim.world import Sensing


def _sense(mm_l=800, mm_r=800, bearing=0, adc=(100, 100), flags=0):
    return Sensing(adc[0], adc[1], bearing, flags, mm_l, mm_r, 0.8, 0.8, bool(flags))


def test_classical_bv_crossed_inhibition_and_goal_bias():
    bv = ClassicalBV()
    left, right = bv.act(None, _sense())
    assert left == right == bv.gains.base
    left, right = bv.act(None, _sense(mm_l=150))  # obstacle on the left: right wheel slows, turn right
    assert right < left
    left, right = bv.act(None, _sense(mm_r=150))
    assert left < right
    left, right = bv.act(None, _sense(bearing=8192))  # goal 45 deg to the left (CCW +): turn left
    assert right > left
    left, right = bv.act(None, _sense(bearing=65536 - 8192))
    assert left > right


def test_qbv_decides_through_the_reference_and_holds_between_decisions():
    p = build_pipeline(target=target_of("arduino-mega"), decision_ticks=3)
    q = [[(s * 7 + a * 3) % 5 - 2.0 for a in range(4)] for s in range(40)]
    ctl = QBV(p, q)
    ctl.reset(None)
    s1 = _sense(adc=(400, 120), bearing=20000)
    d = reference.decide(p, q, 400, 120, 20000, 0)
    assert ctl.act(None, s1) == (d.duty_left / 255, d.duty_right / 255)
    held = ctl.act(None, _sense(adc=(100, 100), bearing=0))
    assert held == (d.duty_left / 255, d.duty_right / 255)
    ctl.act(None, s1)
    d2 = reference.decide(p, q, 100, 100, 0, 0)
    assert ctl.act(None, _sense(adc=(100, 100), bearing=0)) == (d2.duty_left / 255, d2.duty_right / 255)


def test_qbv_int8_and_reflex_between_decisions():
    p = build_pipeline(reflex=Reflex(2.0, 300), target=target_of("arduino-mega"), decision_ticks=2)
    q = [[0.0, 1.0, 0.5, 0.25] for _ in range(40)]
    ctl = QBV(p, q, quantized=True)
    assert ctl.q[0] == [-127, 0, -64, -95] and ctl.memory_bytes() < 1024  # per-row advantages
    ctl.reset(None)
    ctl.act(None, _sense())
    near = _sense(adc=(600, 100))  # something close on the left
    mm_l, mm_r = reference.adc_to_mm(p, 600), reference.adc_to_mm(p, 100)
    assert mm_l < 300 <= mm_r
    dl, dr = reference.duty(p, 1, mm_l, mm_r)
    assert ctl.act(None, near) == (dl / 255, dr / 255)  # reflex follows the distances mid-decision
    assert ctl.last.action == 1 and dr < dl  # the held action; the left reading slows the right wheel


def test_evaluate_prints_both_controllers_and_welch(tmp_path):
    pol = tmp_path / "p.json"
    pf.save(pf.Policy(q=[[0.0, 0.0, 0.0, 0.0] for _ in range(40)]), pol)
    js = tmp_path / "e.json"
    res = CliRunner().invoke(main, ["evaluate", "--policy", str(pol), "--trials", "3", "--quantized",
                                    "--seed", "2", "--json", str(js)])
    assert res.exit_code == 0, res.output + res.stderr
    assert "Q-BV (int8)" in res.output and "classical BV" in res.output
    assert "Welch collisions/episode" in res.output and "t(" in res.output or "n/a" in res.output
    data = json.loads(js.read_text())
    assert data["trials"] == 3 and len(data["controllers"]) == 2 and data["quantized"]


def test_a_stop_outside_is_an_arrival_that_is_not_a_success():
    """``bvq evaluate``'s stops outside the zone (docs/robot.md, issue 21 item 7): the board
    stopped sure it had arrived, and the truth says it is outside; a timeout is not one."""
    from bvq.controllers.episode import EpisodeResult, run_episode
    from bvq.experiments.evaluate import summarize
    from bvq.learn import layouts
    from bvq.sim.config import load_config
    from bvq.sim.world import World

    def res(success, arrived):
        return EpisodeResult(success, 0, 1.0, 1.0, 10, 0.0, [], 0.0, arrived=arrived)

    s = summarize("x", [res(True, True), res(False, True), res(False, False), res(False, True)], 0)
    assert s.stopped_out == 2 and s.successes == 1
    world = World(load_config("static"))
    seed = layouts.eval_layout(21, 0)
    r = run_episode(world, ClassicalBV(), seed, seed)
    assert r.arrived == world.reached == (r.steps < world.max_steps)
