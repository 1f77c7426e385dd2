"""Arena episodes: one robot is run_episode's episode; robots that are in stand still; metrics
split robot-robot contacts from the rest."""

from __future__ import annotations

import pytest

from bvq.controllers.arena_episode import run_arena_episode
from bvq.controllers.classical_bv import ClassicalBV
from bvq.controllers.episode import run_episode
from bvq.controllers.qbv import QBV
from bvq.pipeline.defaults import DEFAULT_POLICY
from bvq.pipeline.policy import load
from bvq.sim import World, load_config
from bvq.sim.arena import Arena, arena_scenario
from bvq.sim.arena_layout import ArenaSpec


@pytest.mark.parametrize("seed", [0, 3])
def test_one_robot_is_run_episodes_episode(seed):
    pol = load(DEFAULT_POLICY)
    pipe = pol.pipeline(World(load_config("static")).pipeline.target)
    single = run_episode(World(load_config("static"), pipe), QBV(pipe, pol.q, True), seed, record=True)
    [multi] = run_arena_episode(Arena(load_config("static"), ArenaSpec("maze", 1), pipelines=[pipe]),
                                [QBV(pipe, pol.q, True)], seed, record=True)
    assert (multi.success, multi.collisions, multi.path_length_m, multi.steps, multi.trajectory) == \
           (single.success, single.collisions, single.path_length_m, single.steps, single.trajectory)
    assert multi.robot_contacts == 0 and multi.wall_contacts == multi.collisions


def test_robots_that_are_in_stand_still_and_contacts_are_split():
    cfg, spec = arena_scenario("swap", 4)
    arena = Arena(cfg, spec)
    res = run_arena_episode(arena, [ClassicalBV() for _ in range(4)], 2, record=True)
    assert sum(r.robot_contacts for r in res) == sum(arena.robot_contacts) > 0
    for r, w in zip(res, arena.worlds):
        assert r.wall_contacts == r.collisions - r.robot_contacts >= 0
        if r.success:
            x, y, _ = r.trajectory[-1]
            assert abs(w.pose[0] - x) < 0.05 and abs(w.pose[1] - y) < 0.05  # parked where it stopped
    assert max(r.steps for r in res) == arena.steps
    again = run_arena_episode(Arena(cfg, spec), [ClassicalBV() for _ in range(4)], 2, record=True)
    assert again == res


def test_the_controller_count_must_match():
    with pytest.raises(ValueError, match="1 controllers for 2 robots"):
        run_arena_episode(Arena(*arena_scenario("swap", 2)), [ClassicalBV()], 0)
