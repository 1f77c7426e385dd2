"""Grid planning kernels shared by the map-based baselines: rasterize, inflate, A*, cost-to-go.

Pure numeric functions on numpy arrays, no world objects (IR-SIM's split of kernels from
objects). Grids are indexed ``[row, col]`` = ``[y, x]``; ``True`` means occupied.
"""

from __future__ import annotations

import heapq
import math
from typing import Iterable, Sequence

import numpy as np

SQRT2 = math.sqrt(2.0)
#: 8-connected moves (drow, dcol, cost)
MOVES = ((-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0),
         (-1, -1, SQRT2), (-1, 1, SQRT2), (1, -1, SQRT2), (1, 1, SQRT2))


def rasterize(rects: Iterable[Sequence[float]], arena_m: float, res_m: float,
              inflate_m: float = 0.0) -> np.ndarray:
    """Occupancy grid of axis-aligned rectangles ``(x0, y0, x1, y1)`` grown by ``inflate_m``.

    A cell is occupied when its centre lies inside an inflated rectangle; the arena border is
    inflated the same way. The Minkowski sum of a box and a disc is approximated by the box
    grown by the radius (conservative at the corners).
    """
    n = int(math.ceil(arena_m / res_m - 1e-9))
    c = (np.arange(n) + 0.5) * res_m
    grid = np.zeros((n, n), dtype=bool)
    for x0, y0, x1, y1 in rects:
        cols = (c >= x0 - inflate_m) & (c <= x1 + inflate_m)
        rows = (c >= y0 - inflate_m) & (c <= y1 + inflate_m)
        grid[np.ix_(rows, cols)] = True
    border = (c < inflate_m) | (c > arena_m - inflate_m)
    grid[border, :] = True
    grid[:, border] = True
    return grid


def octile(a: tuple[int, int], b: tuple[int, int]) -> float:
    dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
    return (dr + dc) + (SQRT2 - 2.0) * min(dr, dc)


def astar(grid: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> list[tuple[int, int]] | None:
    """Shortest 8-connected path from ``start`` to ``goal`` (cells), or None when unreachable.

    Diagonal moves may not cut an occupied corner. The octile heuristic is admissible and
    consistent, so the path is optimal; ties break on (f, h, insertion order): deterministic.
    """
    rows, cols = grid.shape
    if grid[start] or grid[goal]:
        return None
    g = {start: 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    heap = [(octile(start, goal), octile(start, goal), 0, start)]
    closed = set()
    counter = 0
    while heap:
        _, _, _, cur = heapq.heappop(heap)
        if cur in closed:
            continue
        if cur == goal:
            path = [cur]
            while cur in parent:
                cur = parent[cur]
                path.append(cur)
            return path[::-1]
        closed.add(cur)
        r, c = cur
        gc = g[cur]
        for dr, dc, cost in MOVES:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < rows and 0 <= nc < cols) or grid[nr, nc]:
                continue
            if dr and dc and (grid[r + dr, c] or grid[r, c + dc]):
                continue  # no corner cutting
            nxt = (nr, nc)
            ng = gc + cost
            if ng < g.get(nxt, math.inf) - 1e-12:
                g[nxt] = ng
                parent[nxt] = cur
                h = octile(nxt, goal)
                counter += 1
                heapq.heappush(heap, (ng + h, h, counter, nxt))
    return None


def path_cost(path: Sequence[tuple[int, int]]) -> float:
    """Length of a cell path in cells (1 per straight, sqrt 2 per diagonal move)."""
    return sum(SQRT2 if (a[0] != b[0] and a[1] != b[1]) else 1.0 for a, b in zip(path, path[1:]))


def line_free(grid: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    """True when the straight segment between two cell centres crosses only free cells."""
    (r0, c0), (r1, c1) = a, b
    n = int(max(abs(r1 - r0), abs(c1 - c0)) * 2) + 1
    rs = np.rint(np.linspace(r0, r1, n + 1)).astype(int)
    cs = np.rint(np.linspace(c0, c1, n + 1)).astype(int)
    return not bool(grid[rs, cs].any())


def shortcut(grid: np.ndarray, path: Sequence[tuple[int, int]]) -> list[tuple[int, int]]:
    """Greedy line-of-sight smoothing: keep only the waypoints a straight line cannot skip."""
    if len(path) <= 2:
        return list(path)
    out = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not line_free(grid, path[i], path[j]):
            j -= 1
        out.append(path[j])
        i = j
    return out


def cost_to_go(grid: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """Dijkstra distance (cells, 8-connected, no corner cutting) from every cell to ``goal``.

    Occupied and unreachable cells hold ``inf``. This is the navigation function the DWA's
    goal term follows (as a ROS navfn global planner feeds a local DWA).
    """
    rows, cols = grid.shape
    dist = np.full(grid.shape, np.inf)
    if grid[goal]:
        return dist
    dist[goal] = 0.0
    heap = [(0.0, goal)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if d > dist[r, c]:
            continue
        for dr, dc, cost in MOVES:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < rows and 0 <= nc < cols) or grid[nr, nc]:
                continue
            if dr and dc and (grid[r + dr, c] or grid[r, c + dc]):
                continue
            nd = d + cost
            if nd < dist[nr, nc]:
                dist[nr, nc] = nd
                heapq.heappush(heap, (nd, (nr, nc)))
    return dist


def nearest_free(grid: np.ndarray, cell: tuple[int, int], max_r: int = 20) -> tuple[int, int]:
    """The free cell closest to ``cell`` (itself when free): a start inside the inflation."""
    r, c = cell
    rows, cols = grid.shape
    r = min(max(r, 0), rows - 1)
    c = min(max(c, 0), cols - 1)
    if not grid[r, c]:
        return r, c
    best, bd = (r, c), math.inf
    for rad in range(1, max_r + 1):
        r0, r1, c0, c1 = max(r - rad, 0), min(r + rad, rows - 1), max(c - rad, 0), min(c + rad, cols - 1)
        sub = ~grid[r0:r1 + 1, c0:c1 + 1]
        if sub.any():
            rr, cc = np.nonzero(sub)
            d = (rr + r0 - r) ** 2 + (cc + c0 - c) ** 2
            k = int(np.argmin(d))
            if d[k] < bd:
                best, bd = (int(rr[k] + r0), int(cc[k] + c0)), d[k]
            return best
    return best


def distance_transform(grid: np.ndarray, res_m: float) -> np.ndarray:
    """Euclidean distance (m) from each cell centre to the nearest occupied cell centre."""
    from scipy import ndimage  # deferred: scipy takes ~0.4 s to import, and only DWA and A* need it

    return ndimage.distance_transform_edt(~grid) * res_m
