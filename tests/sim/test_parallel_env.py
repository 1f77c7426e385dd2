"""The PettingZoo ParallelEnv over the arena: PettingZoo's own API and seed tests, the one-robot
env is the Gymnasium env, agents leave when done, the shared reward is the team's mean."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

from pettingzoo import test as pettingzoo_test  # in the test extras: pip install -e '.[test]'

from bvq.sim import BvqEnv, load_config
from bvq.sim.arena import Arena, arena_scenario
from bvq.sim.parallel_env import BvqParallelEnv


@pytest.mark.parametrize("scenario, robots, ticks", [("swap", 2, 1), ("crossing", 4, 5), ("static", 3, 5)])
def test_pettingzoos_parallel_api_test_passes_without_warnings(scenario, robots, ticks):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pettingzoo_test.parallel_api_test(BvqParallelEnv(scenario, robots, decision_ticks=ticks), num_cycles=400)


def test_pettingzoos_seed_test_passes():
    pettingzoo_test.parallel_seed_test(lambda: BvqParallelEnv("swap", 3, decision_ticks=5), num_cycles=50)


def test_one_robot_is_the_gymnasium_env():
    multi, single = BvqParallelEnv("static", 1, decision_ticks=5), BvqEnv(load_config("static"), decision_ticks=5)
    obs, _ = multi.reset(seed=4)
    o, _ = single.reset(seed=4)
    rng = np.random.default_rng(0)
    trace_m, trace_s = [int(obs["robot_0"])], [int(o)]
    while multi.agents:
        a = int(rng.integers(multi.action_space("robot_0").n))
        obs, rew, term, trunc, _ = multi.step({"robot_0": a})
        o, r, te, tr, _ = single.step(a)
        trace_m.append((int(obs["robot_0"]), rew["robot_0"], term["robot_0"], trunc["robot_0"]))
        trace_s.append((int(o), r, te, tr))
        if te or tr:
            break
    assert trace_m == trace_s and len(trace_m) > 20 and not multi.agents


def _episode(env, seed=0):
    """Every step's (rewards, terminations, truncations), every robot driving straight ahead."""
    env.reset(seed=seed)
    steps = []
    while env.agents:
        _, rew, term, trunc, _ = env.step({a: 0 for a in env.agents})
        steps.append((rew, term, trunc, list(env.agents)))
    return steps


def test_a_finished_agent_leaves_and_the_shared_reward_is_the_teams_mean():
    own = _episode(BvqParallelEnv("static", 3, decision_ticks=5))
    team = _episode(BvqParallelEnv("static", 3, decision_ticks=5, shared_reward=True))
    assert len(own) == len(team) > 10
    for (rew, term, trunc, left), (shared, *_) in zip(own, team):
        assert set(rew) == set(shared) == set(left) | {a for a in rew if term[a] or trunc[a]}
        assert list(shared.values()) == pytest.approx([sum(rew.values()) / len(rew)] * len(rew))
    assert any(len(set(rew.values())) > 1 for rew, *_ in own)  # on their own the robots are paid differently
    finished = [len(rew) for rew, *_ in own]
    assert finished[0] == 3 and finished == sorted(finished, reverse=True)  # agents leave, never return


def test_robot_contacts_are_reported_per_agent():
    cfg, spec = arena_scenario("swap", 2)
    head_on = Arena(replace(cfg, start_pos_noise_m=0.0, start_heading_noise_rad=0.0), spec)
    env = BvqParallelEnv(arena=head_on, decision_ticks=5)
    env.reset(seed=1)
    for _ in range(100):  # both drive "forward" into each other
        *_, info = env.step({a: 0 for a in env.agents})
    assert [info[a]["robot_contacts"] for a in env.possible_agents] == head_on.robot_contacts
    assert min(head_on.robot_contacts) >= 1 and all(info[a]["collisions"] >= 1 for a in info)
