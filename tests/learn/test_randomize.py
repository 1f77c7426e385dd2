"""``bvq train --randomize N``: training over N units drawn from the spread's training range,
one world each, the episodes taking them in turn; without it training is as before."""

from __future__ import annotations

from bvq.experiments import trials as tr
from bvq.learn.train import prepare, train_policy
from bvq.sim.config import RealityConfig
from bvq.sim.units import draw


def test_each_episode_runs_in_the_next_units_world():
    prepared = prepare("static", 6, 7, "memory-gate", None, randomize=3)
    worlds = prepared[4]
    units = draw(3, 7, "R")
    assert [w.cfg.reality for w in worlds] == [RealityConfig(**u.reality()) for u in units]
    policy, result, _ = train_policy("static", 6, 7, "memory-gate", None, prepared=prepared, randomize=3)
    assert all(w.steps > 0 for w in worlds) and len(result.log) == 6
    assert policy.training["randomize"] == {"units": 3, "kind": "R", "seed": 7}


def test_without_randomize_training_and_its_cache_key_are_unchanged():
    assert "randomize" not in tr.training_spec("memory-gate", "static", 5, 0, {})
    assert tr.training_spec("memory-gate", "static", 5, 0, {}, randomize=4)["randomize"] == 4
    worlds = prepare("static", 5, 0, "memory-gate", None)[4]
    assert len(worlds) == 1 and worlds[0].cfg.reality == RealityConfig()
