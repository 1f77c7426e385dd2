"""The one decision step (bvq.sim.decision) that the trainer and the env share."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bvq.controllers.qbv import QBV
from bvq.learn.learners import greedy
from bvq.learn.variants import get_variant
from bvq.pipeline import reference
from bvq.sim.config import apply_overrides, load_config
from bvq.sim.decision import RewardConfig, decision_step
from bvq.sim.world import World


@pytest.mark.parametrize("variant", ["paper", "hybrid-veer"])  # without and with a BV reflex
def test_drives_the_world_as_the_evaluation_controller_does(variant):
    """Training and evaluation must move the robot alike: the same table, decided every 5 ticks
    by the decision step and by the Q-BV controller, gives the same path tick for tick."""
    pipe = dataclasses.replace(get_variant(variant).pipeline(), decision_ticks=5)
    q = np.random.default_rng(1).normal(size=(pipe.n_states, pipe.n_actions)).tolist()
    cfg = load_config("static")
    ours, theirs = World(cfg, pipeline=pipe), World(cfg, pipeline=pipe)
    sens = ours.reset(3, 3)
    decide = decision_step(ours, ticks=5)
    path, nearest = [], []
    for _ in range(60):
        sens, *_ = decide(sens, greedy(q[reference.encode(pipe, sens.mm_left, sens.mm_right, sens.bearing, sens.flags)]))
        path.append((ours.steps, ours.pose, ours.collisions))
        nearest.append(min(sens.mm_left, sens.mm_right))
    ctl = QBV(pipe, q)
    sensing = theirs.reset(3, 3)
    ctl.reset(theirs)
    expected = []
    while len(expected) < len(path):
        theirs.step(*ctl.act(theirs, sensing))
        sensing = theirs.sense()
        if theirs.steps % 5 == 0:
            expected.append((theirs.steps, theirs.pose, theirs.collisions))
    assert path == expected
    assert len({pose for _, pose, _ in path}) == len(path)  # it kept moving
    if pipe.reflex_gain_q8:
        assert min(nearest) < pipe.reflex_range_mm  # and the reflex had something to steer from


def test_reward_and_early_end_at_the_step_cap():
    cfg = apply_overrides(load_config("static"), {"max_steps": 7})
    world = World(cfg, pipeline=get_variant("paper").pipeline())
    decide = decision_step(world, ticks=5, rewards=RewardConfig(goal=10.0, collision=-5.0, step=-0.25))
    sens = world.reset(0, 0)
    sens, r, new, reached = decide(sens, 0)
    assert world.steps == 5 and not reached
    assert r == -0.25 + -5.0 * new
    sens, r, new, reached = decide(sens, 0)
    assert world.steps == 7  # the cap ends the decision after 2 of its 5 ticks
    assert r == -0.25 + -5.0 * new
    assert sens == world.sense()
