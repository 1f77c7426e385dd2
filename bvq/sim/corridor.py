"""The "corridor" layout kind: warehouse shelving rows with 0.9–1.2 m aisles (paper 5.2).

Shelves are long axis-aligned rectangles running along x from the left wall, so each aisle is
a dead end on the left and opens into one cross aisle along the right wall. Aisle widths are
drawn uniformly from ``[aisle_min_m, aisle_max_m]``; the shelves share what is left of the
arena's height (at least ``clearance_m`` deep each); the cross aisle's width is drawn from the
same range. Each aisle holds 0–2 pallets (0.3–0.5 m long, 0.15–0.3 m deep) standing against one side, so
the free width varies along an aisle. The robot starts at the closed end of a random aisle, heading along it; the goal
is at the open end of the same aisle or of a neighbouring one (then the route turns round a
shelf end). Importing this module registers the kind and the ``"corridor"`` scenario.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from bvq.errors import BvqError
from bvq.sim.config import SCENARIOS, MazeConfig, SimConfig, register_scenario
from bvq.sim.maze import Layout, is_solvable, occupancy_grid, register_layout_kind


def corridor_layout(maze: MazeConfig, robot_radius_m: float, rng: np.random.Generator) -> Layout:
    a = maze.arena_m
    lo, hi = maze.aisle_min_m, maze.aisle_max_m
    min_shelf = max(maze.clearance_m, 0.2)
    if lo + hi + min_shelf > a:
        raise BvqError(f"config: maze.arena_m ({a} m) is too small for two {lo}-{hi} m aisles and a shelf")
    size = (a, a)
    for _ in range(maze.max_tries):
        widths: list[float] = []
        while True:
            w = float(rng.uniform(lo, hi))
            if sum(widths) + w + len(widths) * min_shelf > a:
                break
            widths.append(w)
        n = len(widths)
        shelf = (a - sum(widths)) / (n - 1) if n > 1 else 0.0
        cross = float(rng.uniform(lo, hi))
        x_end = a - cross
        rects = []
        y = 0.0
        centres = []
        for i, w in enumerate(widths):
            centres.append(y + w / 2)
            y += w
            if i < n - 1:
                rects.append((0.0, y, x_end, y + shelf))
                y += shelf
        # pallets: 0-2 boxes per aisle standing against one side, leaving at least
        # aisle_min_m - pallet free (more than the robot needs)
        y = 0.0
        for k, w in enumerate(widths):
            for _p in range(int(rng.integers(0, 3))):
                side = int(rng.integers(2))
                depth = float(rng.uniform(0.15, min(0.3, w - maze.clearance_m - 0.3)))
                length = float(rng.uniform(0.3, 0.5))
                px = float(rng.uniform(0.9, x_end - length - 0.3))
                py0 = y if side == 0 else y + w - depth
                rects.append((px, py0, px + length, py0 + depth))
            y += w + shelf
        i = int(rng.integers(n))
        j = i + int(rng.choice([-1, 0, 1]))
        j = min(max(j, 0), n - 1)
        start = (max(0.3, robot_radius_m + 0.15), centres[i], 0.0)
        goal = (x_end - 0.3, centres[j])
        rt = tuple(rects)
        layout = Layout(rects=rt, start=start, goal=goal, grid=occupancy_grid(rt, size, maze.grid_res_m),
                        grid_res_m=maze.grid_res_m, size=size)
        if is_solvable(layout, robot_radius_m):
            return layout
    raise BvqError(f"config: no solvable 'corridor' layout in {maze.max_tries} tries")  # pragma: no cover


register_layout_kind("corridor", corridor_layout)
if "corridor" not in SCENARIOS:
    register_scenario("corridor", replace(SimConfig(), maze=replace(MazeConfig(), kind="corridor")))
