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


def test_works_without_gymnasium():
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['gymnasium'] = None\n"
        "from bvq.sim.env import BvqEnv\n"
        "e = BvqEnv()\n"
        "o, i = e.reset(seed=1)\n"
        "o2, r, te, tr, info = e.step(e.action_space.sample())\n"
        "assert e.observation_space.contains(o2) and e.unwrapped is e\n"
        "a = e.reset(seed=5)[0]; b = e.reset(seed=5)[0]; assert a == b\n"
        "print('ok', type(e).__mro__[1].__module__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("ok bvq.sim.env")


def test_same_seed_same_episode():
    def run():
        env = BvqEnv(load_config("dynamic"), decision_ticks=3)
        env.reset(seed=11)
        return [env.step(i % 4)[:4] for i in range(300)]

    assert run() == run()
