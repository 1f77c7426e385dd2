"""The gate family of action sets (``gate-b<base>-g<goal>``): a name carries a robot's tuned BV."""

import pytest

from bvq.errors import BvqError
from bvq.pipeline.actions import BV_BASE, BV_GOAL, gate_name, get_action_set


def test_a_gate_name_round_trips_its_gains():
    assert gate_name(BV_BASE, BV_GOAL) == "gate"
    name = gate_name(0.6, 0.35)
    assert name == "gate-b0.6-g0.35"
    bv, off = get_action_set(name).actions
    assert (bv.left, bv.right, bv.goal) == (0.6, 0.6, 0.35) and (off.left, off.goal) == (0.6, 0.0)
    assert get_action_set("gate-b1-g0").actions[0].left == 1.0


@pytest.mark.parametrize("name", ["gate-b0-g0.1", "gate-b0.0-g0.1", "gate-b1.5-g0.1", "gate-b0.6-g2", "gate-b0.6000-g0.1",
                                  "gate-b0.6", "gate-b-0.6-g0.1", "gatex"])
def test_a_name_outside_the_family_is_refused(name):
    with pytest.raises(BvqError, match="unknown action set"):
        get_action_set(name)


def test_gains_no_gate_can_carry_are_refused():
    with pytest.raises(BvqError, match="0 < base <= 1"):
        gate_name(0.0, 0.1)
    with pytest.raises(BvqError, match="0 <= goal <= 1"):
        gate_name(0.6, 1.5)
