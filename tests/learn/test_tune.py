"""The BV's gain grid (bvq.learn.tune): 54 sets, the shipped gains among them, each one a gate
the firmware can run."""

from bvq.controllers.classical_bv import BVGains
from bvq.learn.tune import GRID, points
from bvq.learn.variants import get_variant, with_bv_gains
from bvq.pipeline.actions import get_action_set


def test_the_grid_holds_the_shipped_gains_and_reaches_low():
    pts = points()
    assert len(pts) == 54 == len(set(pts))
    assert BVGains() in pts  # a tuned BV is never worse on validation than the shipped one
    assert min(GRID["k_inh"]) == 0.8 and min(GRID["range_mm"]) == 300


def test_every_point_is_a_gate_the_pipeline_builds():
    for g in points():
        v = with_bv_gains(get_variant("memory-gate"), g.base, g.k_inh, g.k_goal, g.range_mm)
        bv = get_action_set(v.actions).actions[0]
        assert (bv.left, bv.goal) == (g.base, g.k_goal)
        assert v.reflex.range_mm == g.range_mm and abs(v.reflex.gain - g.k_inh * 1000 / g.range_mm) < 1e-12
        v.pipeline("arduino-mega")  # its integer goal gains and reflex fit the C
