"""Static layouts: the arena's obstacle rectangles, start pose, goal and occupancy grid.

A layout kind is a function ``(MazeConfig, np.random.Generator) -> Layout``
registered in :data:`LAYOUT_KINDS`; :func:`generate_layout` dispatches on ``MazeConfig.kind``.
The default ``"grid"`` kind draws a fraction ``density`` of the cells of a square grid and puts
one axis-aligned rectangle inside each, inset by half the clearance from every cell side (and
the grid is inset from the walls), so any two obstacles, and any obstacle and a wall, are at
least ``clearance_m`` apart. Start and goal cells stay empty. Solvability is still checked by a
connected-component search over the grid inflated by the robot radius, and the search's verdict
is what decides: an unsolvable draw is retried, and after ``max_tries`` the config is rejected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from bvq.errors import BvqError
from bvq.sim.config import MazeConfig

Rect = tuple[float, float, float, float]  #: (x0, y0, x1, y1), metres, x0 < x1, y0 < y1


@dataclass(frozen=True, eq=False)
class Layout:
    """One static world. Coordinates in metres, origin at the arena's lower-left inner corner."""

    rects: tuple[Rect, ...]  #: obstacle rectangles (walls not included)
    start: tuple[float, float, float]  #: robot start (x, y, theta), before per-episode jitter
    goal: tuple[float, float]  #: goal centre
    grid: np.ndarray  #: occupancy, bool [iy, ix]: True where a cell overlaps an obstacle
    grid_res_m: float  #: side of one grid cell; cell (iy, ix) spans [ix*res, (ix+1)*res) in x
    size: tuple[float, float]  #: arena width, height inside the walls

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """Grid index (iy, ix) of a point (clamped into the grid)."""
        ny, nx = self.grid.shape
        return (min(max(int(y / self.grid_res_m), 0), ny - 1), min(max(int(x / self.grid_res_m), 0), nx - 1))

    def free_space(self, radius_m: float) -> np.ndarray:
        """Bool [iy, ix]: True where a disc of ``radius_m`` centred on the cell centre fits."""
        return free_space(self.rects, self.size, self.grid_res_m, radius_m)


LayoutFn = Callable[[MazeConfig, np.random.Generator], Layout]
LAYOUT_KINDS: dict[str, LayoutFn] = {}


def register_layout_kind(name: str, fn: LayoutFn) -> None:
    """Make ``MazeConfig(kind=name)`` use ``fn`` (e.g. an experiments module's "corridor")."""
    LAYOUT_KINDS[name] = fn


def generate_layout(maze: MazeConfig, robot_radius_m: float, rng: np.random.Generator) -> Layout:
    """A solvable layout of ``maze.kind`` drawn from ``rng``; impossible configs raise BvqError."""
    fn = LAYOUT_KINDS.get(maze.kind)
    if fn is None:
        raise BvqError(f"config: maze.kind {maze.kind!r} is unknown (choose from {', '.join(LAYOUT_KINDS)})")
    return fn(maze, robot_radius_m, rng)


# --------------------------------------------------------------------------- grid helpers


def _grid_shape(size: tuple[float, float], res: float) -> tuple[int, int]:
    return (max(1, math.ceil(size[1] / res - 1e-9)), max(1, math.ceil(size[0] / res - 1e-9)))


def occupancy_grid(rects, size: tuple[float, float], res: float) -> np.ndarray:
    """Bool [iy, ix] grid, True where a cell overlaps a rectangle (conservative)."""
    ny, nx = _grid_shape(size, res)
    grid = np.zeros((ny, nx), dtype=bool)
    for x0, y0, x1, y1 in rects:
        ix0, iy0 = max(0, int(math.floor(x0 / res))), max(0, int(math.floor(y0 / res)))
        ix1, iy1 = min(nx, int(math.ceil(x1 / res))), min(ny, int(math.ceil(y1 / res)))
        grid[iy0:iy1, ix0:ix1] = True
    return grid


def free_space(rects, size: tuple[float, float], res: float, radius: float) -> np.ndarray:
    """Bool [iy, ix]: True where a disc of ``radius`` at the cell centre touches no rectangle
    and no wall (exact disc-rectangle distance at the cell centres)."""
    ny, nx = _grid_shape(size, res)
    cx = (np.arange(nx) + 0.5) * res
    cy = (np.arange(ny) + 0.5) * res
    free = np.ones((ny, nx), dtype=bool)
    free[:, (cx < radius) | (cx > size[0] - radius)] = False
    free[(cy < radius) | (cy > size[1] - radius), :] = False
    r2 = radius * radius
    for x0, y0, x1, y1 in rects:
        ix0 = max(0, int(math.floor((x0 - radius) / res)))
        ix1 = min(nx, int(math.ceil((x1 + radius) / res)) + 1)
        iy0 = max(0, int(math.floor((y0 - radius) / res)))
        iy1 = min(ny, int(math.ceil((y1 + radius) / res)) + 1)
        if ix0 >= ix1 or iy0 >= iy1:
            continue
        dx = np.maximum(np.maximum(x0 - cx[ix0:ix1], 0.0), cx[ix0:ix1] - x1)
        dy = np.maximum(np.maximum(y0 - cy[iy0:iy1], 0.0), cy[iy0:iy1] - y1)
        free[iy0:iy1, ix0:ix1] &= (dy[:, None] ** 2 + dx[None, :] ** 2) >= r2
    return free


def connected(free: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    """True when cells ``a`` and ``b`` are in the same 4-connected component of ``free``."""
    if not (free[a] and free[b]):
        return False
    from scipy import ndimage  # deferred: scipy takes ~0.4 s to import, and only this check needs it

    labels, _ = ndimage.label(free)
    return bool(labels[a] == labels[b])


def is_solvable(layout: Layout, radius_m: float) -> bool:
    """A disc of ``radius_m`` can travel from the start to the goal (grid path search)."""
    free = layout.free_space(radius_m)
    return connected(free, layout.cell_of(*layout.start[:2]), layout.cell_of(*layout.goal))


# --------------------------------------------------------------------------- "grid" kind


def grid_layout(maze: MazeConfig, robot_radius_m: float, rng: np.random.Generator) -> Layout:
    """The paper's static maze: ``density`` of the grid cells hold one rectangle each."""
    c = maze.clearance_m
    n = int((maze.arena_m - c) / maze.cell_m + 1e-9)
    room = maze.cell_m - c
    if room <= 0:
        raise BvqError(
            f"config: maze.cell_m ({maze.cell_m} m) must exceed maze.clearance_m ({c} m): no room for obstacles"
        )
    if n < 2:
        raise BvqError(
            f"config: maze.arena_m ({maze.arena_m} m) holds fewer than 2 cells of {maze.cell_m} m "
            f"with {c} m clearance: no room for a start and a goal"
        )
    n_cells = n * n
    k = int(round(maze.density * n_cells))
    if k > n_cells - 2:
        raise BvqError(
            f"config: maze.density {maze.density} fills {k} of {n_cells} cells: start and goal need 2 free cells"
        )
    off = (maze.arena_m - n * maze.cell_m) / 2.0
    size = (maze.arena_m, maze.arena_m)
    for _ in range(maze.max_tries):
        s_row, g_row = int(rng.integers(n)), int(rng.integers(n))
        start_cell, goal_cell = s_row * n + 0, g_row * n + (n - 1)  # start in column 0, goal in the last
        others = [i for i in range(n_cells) if i != start_cell and i != goal_cell]
        chosen = sorted(int(others[j]) for j in rng.choice(len(others), size=k, replace=False)) if k else []
        rects = []
        for cell in chosen:
            row, col = divmod(cell, n)
            w = room * float(rng.uniform(maze.min_size_frac, 1.0))
            h = room * float(rng.uniform(maze.min_size_frac, 1.0))
            x0 = off + col * maze.cell_m + c / 2 + float(rng.uniform(0.0, room - w))
            y0 = off + row * maze.cell_m + c / 2 + float(rng.uniform(0.0, room - h))
            rects.append((x0, y0, x0 + w, y0 + h))
        sx = off + 0.5 * maze.cell_m
        sy = off + (s_row + 0.5) * maze.cell_m
        gx = off + (n - 0.5) * maze.cell_m
        gy = off + (g_row + 0.5) * maze.cell_m
        rt = tuple(rects)
        layout = Layout(
            rects=rt,
            start=(sx, sy, math.atan2(gy - sy, gx - sx)),
            goal=(gx, gy),
            grid=occupancy_grid(rt, size, maze.grid_res_m),
            grid_res_m=maze.grid_res_m,
            size=size,
        )
        if is_solvable(layout, robot_radius_m):
            return layout
    raise BvqError(
        f"config: no solvable {maze.kind!r} layout in {maze.max_tries} tries "
        f"(density {maze.density}, cell {maze.cell_m} m, clearance {c} m, robot radius {robot_radius_m} m)"
    )


register_layout_kind("grid", grid_layout)
