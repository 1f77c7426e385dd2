"""The Gymnasium-style env."""

from __future__ import annotations

import warnings

import pytest

from bvq.sim import BvqEnv, RewardConfig, load_config

gym = pytest.importorskip("gymnasium")


@pytest.mark.parametrize("scenario", ["static", "dynamic", "noisy"])
def test_check_env_passes_without_warnings(scenario):
    from gymnasium.utils.env_checker import check_env

    env = BvqEnv(load_config(scenario))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)


def test_rewards_and_episode_end():
    env = BvqEnv(load_config("static"), rewards=RewardConfig(goal=10, collision=-5, step=-0.1), decision_ticks=5)
    obs, info = env.reset(seed=3, options={"layout_seed": 9})
    assert env.observation_space.contains(obs) and info["steps"] == 0
    total_coll = 0
    while True:
        obs, r, term, trunc, info = env.step(0)
        total_coll += info["new_collisions"]
        assert r == pytest.approx(-0.1 - 5 * info["new_collisions"] + (10 if term else 0))
        if term or trunc:
            break
    assert info["collisions"] == total_coll
    assert trunc != term
    assert info["steps"] <= env.cfg.max_steps
