"""Maze generation: clearance, free start/goal and solvability over many seeds and configs."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bvq.errors import BvqError
from bvq.robot import DEFAULT as ROBOT
from bvq.sim import generate_layout, load_config
from bvq.sim import maze as maze_mod

CFG = load_config("static")


def _gap(a, b) -> float:
    """Euclidean distance between two axis-aligned rectangles (0 when they overlap)."""
    dx = max(a[0] - b[2], b[0] - a[2], 0.0)
    dy = max(a[1] - b[3], b[1] - a[3], 0.0)
    return math.hypot(dx, dy)


def _point_rect(px, py, r) -> float:
    return math.hypot(max(r[0] - px, 0.0, px - r[2]), max(r[1] - py, 0.0, py - r[3]))


def _bfs_solvable(layout, radius, res=0.05) -> bool:
    """Independent check: 4-connected BFS over cell centres where the robot disc fits."""
    w, h = layout.size
    nx, ny = int(math.ceil(w / res)), int(math.ceil(h / res))

    def fits(ix, iy):
        x, y = (ix + 0.5) * res, (iy + 0.5) * res
        if x < radius or y < radius or x > w - radius or y > h - radius:
            return False
        return all(_point_rect(x, y, r) >= radius for r in layout.rects)

    start = (int(layout.start[0] / res), int(layout.start[1] / res))
    goal = (int(layout.goal[0] / res), int(layout.goal[1] / res))
    if not fits(*start):
        return False
    seen, todo = {start}, deque([start])
    while todo:
        c = todo.popleft()
        if c == goal:
            return True
        for d in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            n = (c[0] + d[0], c[1] + d[1])
            if 0 <= n[0] < nx and 0 <= n[1] < ny and n not in seen and fits(*n):
                seen.add(n)
                todo.append(n)
    return False


def _check(layout, maze, robot):
    c = maze.clearance_m
    w, h = layout.size
    eps = 1e-9
    for i, a in enumerate(layout.rects):
        assert a[0] < a[2] and a[1] < a[3]
        assert min(a[0], a[1], w - a[2], h - a[3]) >= c - eps, "clearance to the walls"
        for b in layout.rects[i + 1 :]:
            assert _gap(a, b) >= c - eps, "clearance between obstacles"
    for px, py in (layout.start[:2], layout.goal):
        assert all(_point_rect(px, py, r) > robot.radius_m for r in layout.rects), "start/goal free"
        assert robot.radius_m < px < w - robot.radius_m and robot.radius_m < py < h - robot.radius_m
    n_cells = int((maze.arena_m - c) / maze.cell_m + 1e-9) ** 2
    assert len(layout.rects) == round(maze.density * n_cells)
    # the grid covers the arena; float noise in its size (2.0000000000000004 m) adds no cell
    cells = (math.ceil(h / maze.grid_res_m - 1e-9), math.ceil(w / maze.grid_res_m - 1e-9))
    assert layout.grid.dtype == bool and layout.grid.shape == cells
    for r in layout.rects:  # every obstacle's centre is marked occupied
        iy, ix = layout.cell_of((r[0] + r[2]) / 2, (r[1] + r[3]) / 2)
        assert layout.grid[iy, ix]


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**63 - 1))
def test_default_maze_properties_over_seeds(seed):
    layout = generate_layout(CFG.maze, ROBOT.radius_m, np.random.default_rng(seed))
    _check(layout, CFG.maze, ROBOT)
    assert maze_mod.is_solvable(layout, ROBOT.radius_m)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1))
def test_solvable_by_an_independent_search(seed):
    layout = generate_layout(CFG.maze, ROBOT.radius_m, np.random.default_rng(seed))
    assert _bfs_solvable(layout, ROBOT.radius_m)


@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    density=st.floats(0.0, 0.9),
    arena=st.floats(2.0, 6.0),
    cell=st.floats(0.45, 1.0),
    extra=st.floats(0.0, 0.1),
    frac=st.floats(0.1, 1.0),
)
def test_maze_properties_over_configs(seed, density, arena, cell, extra, frac):
    robot = ROBOT
    maze = replace(CFG.maze, density=density, arena_m=arena, cell_m=cell, clearance_m=robot.diameter_m + extra, min_size_frac=frac)
    try:
        layout = generate_layout(maze, robot.radius_m, np.random.default_rng(seed))
    except BvqError as e:  # only the documented impossible cases
        msg = str(e)
        if "no solvable" in msg:
            # The search runs on cell centres grid_res_m apart: a gap narrower than one
            # diameter plus one grid cell may hold no centre where the robot fits. With at
            # least that much margin every gap (and the outer ring) is passable.
            assert extra < maze.grid_res_m
        else:
            assert "start and goal need 2 free cells" in msg or "fewer than 2 cells" in msg
        return
    _check(layout, maze, robot)
    assert maze_mod.is_solvable(layout, robot.radius_m)


def test_same_seed_same_layout():
    a = generate_layout(CFG.maze, ROBOT.radius_m, np.random.default_rng(42))
    b = generate_layout(CFG.maze, ROBOT.radius_m, np.random.default_rng(42))
    c = generate_layout(CFG.maze, ROBOT.radius_m, np.random.default_rng(43))
    assert a.rects == b.rects and a.start == b.start and a.goal == b.goal and (a.grid == b.grid).all()
    assert a.rects != c.rects


@pytest.mark.parametrize(
    "change, msg",
    [
        (dict(density=1.0), "start and goal need 2 free cells"),
        (dict(cell_m=0.2), "must exceed maze.clearance_m"),
        (dict(arena_m=1.0), "fewer than 2 cells"),
        (dict(kind="nope"), "maze.kind 'nope' is unknown"),
    ],
)
def test_impossible_configs_fail_with_one_clear_line(change, msg):
    with pytest.raises(BvqError, match=msg) as e:
        generate_layout(replace(CFG.maze, **change), ROBOT.radius_m, np.random.default_rng(0))
    assert "\n" not in str(e.value)


def test_unsolvable_draws_are_retried_then_rejected(monkeypatch):
    calls = []
    monkeypatch.setattr(maze_mod, "is_solvable", lambda layout, r: calls.append(1) or False)
    with pytest.raises(BvqError, match=r"no solvable 'grid' layout in 7 tries"):
        generate_layout(replace(CFG.maze, max_tries=7), ROBOT.radius_m, np.random.default_rng(0))
    assert len(calls) == 7


def test_free_space_blocks_walls_and_obstacles():
    layout = generate_layout(CFG.maze, ROBOT.radius_m, np.random.default_rng(1))
    free = layout.free_space(ROBOT.radius_m)
    assert not free[layout.grid].any()  # occupied cells never fit the robot
    assert not free[0, :].any() and not free[:, -1].any()
    assert free[layout.cell_of(*layout.start[:2])] and free[layout.cell_of(*layout.goal)]


def test_layout_kinds_are_pluggable():
    def tiny(maze, robot, rng):
        size = (maze.arena_m, maze.arena_m)
        return maze_mod.Layout((), (0.5, 0.5, 0.0), (1.5, 1.5), maze_mod.occupancy_grid((), size, maze.grid_res_m), maze.grid_res_m, size)

    maze_mod.register_layout_kind("test-empty", tiny)
    try:
        layout = generate_layout(replace(CFG.maze, kind="test-empty"), ROBOT.radius_m, np.random.default_rng(0))
        assert layout.rects == () and layout.goal == (1.5, 1.5)
    finally:
        del maze_mod.LAYOUT_KINDS["test-empty"]
