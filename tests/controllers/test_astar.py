"""A* and the grid kernels on hand-made grids with known answers (no simulator)."""

import math

import numpy as np
import pytest

from bvq.controllers.planning import (
    SQRT2,
    astar,
    cost_to_go,
    line_free,
    nearest_free,
    path_cost,
    rasterize,
    shortcut,
)


def grid_from(rows):
    return np.array([[c == "#" for c in r] for r in rows])


def test_straight_line_in_empty_grid():
    g = np.zeros((5, 7), bool)
    path = astar(g, (2, 0), (2, 6))
    assert path == [(2, c) for c in range(7)]
    assert path_cost(path) == 6


def test_diagonal_is_optimal():
    g = np.zeros((6, 6), bool)
    path = astar(g, (0, 0), (5, 5))
    assert len(path) == 6 and path_cost(path) == pytest.approx(5 * SQRT2)


def test_known_shortest_path_round_a_wall():
    g = grid_from([
        ".......",
        "..###..",
        "....#..",
        "S...#.G",
        "....#..",
        ".......",
    ])
    path = astar(g, (3, 0), (3, 6))
    # by hand: two diagonals and one step to (5, 3); under the wall's foot to (5, 5) (a diagonal
    # into (5, 4) would cut the wall's corner); a diagonal and one step up to G: 4 + 3*sqrt 2
    assert path[0] == (3, 0) and path[-1] == (3, 6)
    assert path_cost(path) == pytest.approx(4 + 3 * SQRT2)
    assert all(not g[c] for c in path)


def test_no_corner_cutting():
    g = grid_from([
        ".#",
        "#.",
    ])
    assert astar(g, (0, 0), (1, 1)) is None


def test_unreachable_and_blocked_endpoints():
    g = grid_from([
        "..#..",
        "..#..",
        "..#..",
    ])
    assert astar(g, (0, 0), (0, 4)) is None
    assert astar(g, (0, 2), (0, 4)) is None


def test_cost_to_go_matches_astar_everywhere():
    rng = np.random.default_rng(3)
    g = rng.random((12, 12)) < 0.25
    g[0, 0] = g[11, 11] = False
    d = cost_to_go(g, (11, 11))
    for cell in [(0, 0), (5, 6), (2, 9), (10, 1)]:
        if g[cell]:
            continue
        p = astar(g, cell, (11, 11))
        if p is None:
            assert math.isinf(d[cell])
        else:
            assert d[cell] == pytest.approx(path_cost(p))


def test_shortcut_keeps_free_lines():
    g = np.zeros((10, 10), bool)
    g[3:7, 5] = True
    p = astar(g, (5, 0), (5, 9))
    s = shortcut(g, p)
    assert s[0] == p[0] and s[-1] == p[-1] and len(s) < len(p)
    assert all(line_free(g, a, b) for a, b in zip(s, s[1:]))


def test_rasterize_inflates_boxes_and_border():
    g = rasterize([(1.0, 1.0, 1.2, 1.2)], 2.0, 0.1, inflate_m=0.1)
    assert g[10, 10] and g[9, 12] and not g[8, 11] and not g[5, 5]
    assert g[0, 5] and g[19, 5] and not g[2, 5]


def test_nearest_free():
    g = np.zeros((5, 5), bool)
    g[2, 2] = True
    assert nearest_free(g, (2, 2)) != (2, 2)
    assert not g[nearest_free(g, (2, 2))]
    assert nearest_free(g, (0, 0)) == (0, 0)
