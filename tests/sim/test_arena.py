"""Several robots in one arena: one robot is the one-robot world byte for byte; robots collide,
see each other, keep their own profiles and seeds; placements and their bad inputs."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from bvq.errors import BvqError
from bvq.robot import DEFAULT
from bvq.robot.profile import validate as validate_robot
from bvq.sim import World, load_config
from bvq.sim.arena import Arena, arena_scenario, profiles_for
from bvq.sim.arena_layout import ArenaSpec


def _drive(i: int) -> tuple[float, float]:
    return 0.8, 0.5 if (i // 100) % 2 else 0.8


def _small():
    return validate_robot(replace(DEFAULT, body=replace(DEFAULT.body, radius_mm=70.0),
                                  drive=replace(DEFAULT.drive, wheelbase_mm=120.0)))


@pytest.mark.parametrize("fast", [True, False])
@pytest.mark.parametrize("scenario", ["static", "dynamic", "noisy", "corridor"])
def test_a_one_robot_arena_is_the_one_robot_world_byte_for_byte(scenario, fast):
    cfg = load_config(scenario)
    w, a = World(cfg, record=True, fast=fast), Arena(cfg, ArenaSpec("maze", 1), record=True, fast=fast)
    one, arena = [w.reset(7)], [a.reset(7)[0]]
    for i in range(1200):
        one.append((w.step(*_drive(i)), w.sense(), w.movers, w.pose))
        arena.append((a.step([_drive(i)])[0], a.sense()[0], a.worlds[0].movers, a.worlds[0].pose))
    r = a.worlds[0]
    assert repr(one).encode() == repr(arena).encode()
    assert (w.trajectory, w.impact_speeds, w.path_length, w.board.odo.pose_mm) == \
           (r.trajectory, r.impact_speeds, r.path_length, r.board.odo.pose_mm)
    assert w.collisions > 0 and a.robot_contacts == [0]


def _run(a: Arena, seed: int, ticks: int = 600):
    out = [a.reset(seed)]
    for _ in range(ticks):
        out.append((a.step([(0.8, 0.8)] * len(a.worlds)), [w.pose for w in a.worlds]))
    return repr(out).encode()


@pytest.mark.parametrize("scenario", ["swap", "crossing", "static", "noisy"])
def test_same_seed_same_bytes_and_history_does_not_leak(scenario):
    cfg, spec = arena_scenario(scenario, 4)
    a = Arena(cfg, spec)
    first = _run(a, 3)
    _run(a, 5)
    assert _run(a, 3) == first == _run(Arena(cfg, spec), 3)
    assert _run(a, 4) != first


def test_robots_collide_with_each_other_and_count_it():
    cfg, spec = arena_scenario("swap", 2)
    a = Arena(replace(cfg, start_pos_noise_m=0.0, start_heading_noise_rad=0.0), spec)  # head on
    a.reset(0)
    r0, r1 = a.worlds
    closest = math.inf
    for _ in range(1000):
        a.step([(0.8, 0.8), (0.8, 0.8)])
        (x0, y0, _), (x1, y1, _) = r0.pose, r1.pose
        closest = min(closest, math.hypot(x1 - x0, y1 - y0))
    assert a.robot_contacts[0] >= 1 and a.robot_contacts[1] >= 1
    assert r0.collisions >= a.robot_contacts[0]
    # head on at full traction the bodies press about 5 mm into each other; they never pass
    assert closest >= 2 * DEFAULT.radius_m - 0.01 and r0.pose[0] < r1.pose[0]


def _facing(spec_gap: float, profiles=()):
    """Robot 0 at (1, 2) looking east, robot 1 (if any) straight ahead, its rim ``spec_gap`` from robot 0's."""
    n = 2 if spec_gap is not None else 1
    starts = [(1.0, 2.0, 0.0)] + ([(1.0 + 2 * DEFAULT.radius_m + spec_gap, 2.0, math.pi)] if n == 2 else [])
    goals = [(3.5, 2.0)] + ([(0.5, 2.0)] if n == 2 else [])
    cfg = replace(load_config("static"), start_pos_noise_m=0.0, start_heading_noise_rad=0.0)
    cfg = replace(cfg, maze=replace(cfg.maze, density=0.0))
    return Arena(cfg, ArenaSpec("given", n, tuple(starts), tuple(goals)), profiles)


def test_each_robots_rays_see_the_other_robots_body_but_not_its_own():
    alone = _facing(None).reset(0)[0]
    with_other = _facing(0.12).reset(0)
    assert alone.range_left_m > 1.0 and alone.range_right_m > 1.0
    for s in with_other:  # each sees the other's rim a little over 0.12 m ahead (the beams splay 15 deg)
        assert 0.12 < s.range_left_m < 0.16 and 0.12 < s.range_right_m < 0.16
        assert s.mm_left < 200 and s.mm_right < 200


def test_each_robot_keeps_its_own_profile():
    small = _small()
    a = _facing(0.12, [DEFAULT, small])
    a.reset(0)
    assert [w.shape.radius for w in a.worlds] == [DEFAULT.radius_m, small.radius_m]
    assert profiles_for(3, [small]) == [small] * 3 and profiles_for(2, []) == [DEFAULT] * 2


def test_placements_swap_crossing_and_maze():
    cfg, spec = arena_scenario("swap", 4)
    a = Arena(cfg, spec)
    lay, starts, goals = a.placed(0)
    assert lay.rects == ()
    for (x, y, th), (gx, gy) in zip(starts, goals):
        assert (gx + x, gy + y) == pytest.approx((4.0, 4.0))  # opposite through the centre
        assert th == pytest.approx(math.atan2(gy - y, gx - x))
    assert starts[0][0] < 1.0 and goals[0][0] > 3.0  # robot 0 goes west to east
    cfg, spec = arena_scenario("crossing", 4)
    _, starts, goals = Arena(cfg, spec).placed(0)
    assert [round(s[2] / (math.pi / 2)) for s in starts] == [0, 1, 0, 1]  # east, north, east, north
    cfg, spec = arena_scenario("static", 5)
    lay, starts, goals = Arena(cfg, spec).placed(9)
    assert starts[0] == lay.start and goals[0] == lay.goal and len(set(starts)) == 5
    assert all(x < lay.start[0] + cfg.maze.cell_m for x, _, _ in starts)


@pytest.mark.parametrize("make, message", [
    (lambda: Arena(replace(arena_scenario("swap", 8)[0], maze=replace(load_config("static").maze, arena_m=1.5,
                                                                      density=0.0)), ArenaSpec("swap", 8)),
     "arena: 8 robots do not fit a 1.5 m arena's swap circle with 0.27 m clearance"),
    (lambda: Arena(replace(arena_scenario("swap", 8)[0], maze=replace(load_config("static").maze, arena_m=1.5,
                                                                      density=0.0)), ArenaSpec("crossing", 8)),
     "arena: 8 robots do not fit a 1.5 m arena's crossing lanes"),
    (lambda: Arena(arena_scenario("swap", 2)[0], ArenaSpec("given", 2, ((1.0, 1.0, 0.0), (1.0, 1.0, 0.0)),
                                                           ((3.0, 1.0), (3.0, 2.0)))),
     "arena: robots 0 and 1 start 0.00 m apart, closer than their bodies"),
    (lambda: Arena(load_config("static"), ArenaSpec("given", 1, ((1.0, 1.0, 0.0),), ((3.0, 1.0),))),
     "arena: robot 0 starts at (1.00, 1.00), inside or against an obstacle"),
    (lambda: Arena(load_config("static"), ArenaSpec("swap", 2), [DEFAULT, DEFAULT, DEFAULT]),
     "arena: 3 robot profiles for 2 robots: give at most one per robot"),
    (lambda: Arena(load_config("static"), ArenaSpec("swap", 9)), "arena: 9 robots: an arena holds 1 to 8"),
    (lambda: Arena(load_config("dynamic"), ArenaSpec("maze", 2)), "arena: moving discs run with one robot only"),
    (lambda: Arena(load_config("static"), ArenaSpec("given", 1, ((1.0, 1.0, 0.0),), ())), "1 starts and 1 goals"),
    (lambda: Arena(load_config("static"), ArenaSpec("given", 1, ((0.05, 1.0, 0.0),), ((3.0, 1.0),))),
     "arena: robot 0 starts at (0.05, 1.00) is not 0.09 m inside"),
    (lambda: arena_scenario("ring", 2), "unknown scenario 'ring'"),
    (lambda: Arena(load_config("static"), ArenaSpec("ring", 2)), "arena: placement 'ring' is unknown"),
    (lambda: Arena(load_config("static"), ArenaSpec("swap", 1, ((1.0, 1.0, 0.0),), ((3.0, 1.0),))),
     "arena: starts and goals are given with placement 'given' only, not 'swap'"),
    (lambda: Arena(load_config("static"), ArenaSpec("swap", 2), pipelines=[None]), "arena: 1 pipelines for 2 robots"),
])
def test_bad_arenas_fail_in_one_line(make, message):
    with pytest.raises(BvqError) as e:
        a = make()
        a.reset(0)
    assert message in str(e.value) and "\n" not in str(e.value)


def test_a_maze_without_room_for_the_robots_says_so():
    cfg = load_config("static")
    cfg = replace(cfg, maze=replace(cfg.maze, arena_m=2.0, density=0.5, max_tries=3))
    with pytest.raises(BvqError, match="no room for 8 robots with 0.27 m clearance"):
        Arena(cfg, ArenaSpec("maze", 8)).reset(0)
