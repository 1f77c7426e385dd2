"""Where the robots of an arena start and where each one's goal is (:mod:`bvq.sim.arena`).

Four placements, each over a layout's walls and obstacles:

* ``swap``: the robots sit evenly on a circle about the arena's centre and each heads for the
  point opposite its start, so they exchange places (robot 0 starts west, as the maze's robot).
* ``crossing``: even robots drive west to east, odd ones south to north, in lanes spaced one
  body and one clearance apart about the centre: every eastbound path crosses every northbound one.
* ``maze``: robot 0 takes the layout's own start and goal (a one-robot arena is the one-robot
  world); the others start within a cell of the start's column and end within a cell of the
  goal's, drawn from the layout seed, each pair joined by a free path for its body.
* ``given``: the starts (x, y, theta) and goals (x, y) the caller names.

Every placement keeps two starts (and two goals) at least their bodies plus ``maze.clearance_m``
apart and every body ``maze.clearance_m`` from the walls; one that cannot is a one-line error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bvq.errors import BvqError
from bvq.sim.maze import Layout, connected

WHERE = "arena"
PLACEMENTS = ("swap", "crossing", "maze", "given")
MAX_ROBOTS = 8

Pose = tuple[float, float, float]
Point = tuple[float, float]


@dataclass(frozen=True)
class ArenaSpec:
    """How many robots and how they are placed (``starts`` and ``goals`` for ``given`` only)."""

    placement: str = "swap"
    robots: int = 2
    starts: tuple[Pose, ...] = ()
    goals: tuple[Point, ...] = ()


def _fail(msg: str) -> None:
    raise BvqError(f"{WHERE}: {msg}")


def check_spec(spec: ArenaSpec) -> ArenaSpec:
    """The spec's own rules (counts and names), before any layout is drawn."""
    if spec.placement not in PLACEMENTS:
        _fail(f"placement {spec.placement!r} is unknown (choose from {', '.join(PLACEMENTS)})")
    if not 1 <= spec.robots <= MAX_ROBOTS:
        _fail(f"{spec.robots} robots: an arena holds 1 to {MAX_ROBOTS}")
    given = spec.placement == "given"
    if given and (len(spec.starts) != spec.robots or len(spec.goals) != spec.robots):
        _fail(f"{spec.robots} robots need {spec.robots} starts and {spec.robots} goals, "
              f"got {len(spec.starts)} and {len(spec.goals)}")
    if not given and (spec.starts or spec.goals):
        _fail(f"starts and goals are given with placement 'given' only, not {spec.placement!r}")
    return spec


def _heading(start: Point, goal: Point) -> float:
    return math.atan2(goal[1] - start[1], goal[0] - start[0])


def _spaced(points, radii, gap: float, what: str) -> None:
    """Any two bodies at ``points`` at least ``gap`` apart, rim to rim."""
    for i in range(len(points)):
        for j in range(i):
            d = math.hypot(points[i][0] - points[j][0], points[i][1] - points[j][1])
            if d < radii[i] + radii[j] + gap - 1e-9:
                _fail(f"robots {j} and {i} {what} {d:.2f} m apart, closer than their bodies and the "
                      f"{gap:g} m clearance ({radii[i] + radii[j] + gap:.2f} m): give each its own place")


def _inside(points, radii, size, gap: float, what: str) -> None:
    for k, (x, y) in enumerate(points):
        m = radii[k] + gap
        if not (m <= x <= size[0] - m and m <= y <= size[1] - m):
            _fail(f"robot {k} {what} ({x:.2f}, {y:.2f}) is not {m:.2f} m inside the {size[0]:g} x {size[1]:g} m "
                  "arena's walls")


def swap(n: int, lay: Layout, radii, gap: float) -> tuple[list[Pose], list[Point]]:
    w, h = lay.size
    r_max = max(radii)
    ring = min(w, h) / 2.0 - r_max - gap
    if ring <= 0 or (n > 1 and 2.0 * ring * math.sin(math.pi / n) < 2.0 * r_max + gap):
        _fail(f"{n} robots do not fit a {w:g} m arena's swap circle with {gap:g} m clearance "
              f"(each needs {2 * r_max + gap:.2f} m of the circle)")
    cx, cy = w / 2.0, h / 2.0
    pts = [(cx + ring * math.cos(math.pi + 2 * math.pi * k / n), cy + ring * math.sin(math.pi + 2 * math.pi * k / n))
           for k in range(n)]
    goals = [(2 * cx - x, 2 * cy - y) for x, y in pts]
    return [(x, y, _heading((x, y), g)) for (x, y), g in zip(pts, goals)], goals


def crossing(n: int, lay: Layout, radii, gap: float) -> tuple[list[Pose], list[Point]]:
    w, h = lay.size
    r_max = max(radii)
    lane = 2.0 * r_max + gap
    east, north = (n + 1) // 2, n // 2
    edge = r_max + gap
    span = (max(east, north) - 1) * lane
    if span > min(w, h) - 2.0 * (edge + lane):
        _fail(f"{n} robots do not fit a {min(w, h):g} m arena's crossing lanes with {gap:g} m clearance "
              f"({max(east, north)} lanes of {lane:.2f} m)")
    starts: list[Pose] = []
    goals: list[Point] = []
    for k in range(n):
        i = k // 2
        m = east if k % 2 == 0 else north
        off = (i - (m - 1) / 2.0) * lane
        if k % 2 == 0:
            s, g = (edge, h / 2.0 + off), (w - edge, h / 2.0 + off)
        else:
            s, g = (w / 2.0 + off, edge), (w / 2.0 + off, h - edge)
        starts.append((s[0], s[1], _heading(s, g)))
        goals.append(g)
    return starts, goals


def _strip(free: np.ndarray, lay: Layout, x_lo: float, x_hi: float) -> list[Point]:
    iy, ix = np.nonzero(free)
    res = lay.grid_res_m
    xs, ys = (ix + 0.5) * res, (iy + 0.5) * res
    keep = (xs >= x_lo) & (xs <= x_hi)
    return list(zip(xs[keep].tolist(), ys[keep].tolist()))


def _pick(cands: list[Point], fixed: Point, n: int, radii, gap: float, rng) -> list[Point] | None:
    """``fixed`` and ``n - 1`` candidates, each ``gap`` from the others rim to rim (greedy, in a
    seeded random order)."""
    chosen = [fixed]
    for j in rng.permutation(len(cands)).tolist():
        if len(chosen) == n:
            break
        p = cands[j]
        k = len(chosen)
        if all(math.hypot(p[0] - q[0], p[1] - q[1]) >= radii[k] + radii[i] + gap for i, q in enumerate(chosen)):
            chosen.append(p)
    return chosen if len(chosen) == n else None


def maze(n: int, lay: Layout, radii, gap: float, cell_m: float, tries: int,
         rng: np.random.Generator) -> tuple[list[Pose], list[Point]]:
    r_max = max(radii)
    free = lay.free_space(r_max + gap / 2.0)
    path_free = lay.free_space(r_max)
    sx, sy, sth = lay.start
    west = _strip(free, lay, 0.0, sx + cell_m)
    east = _strip(free, lay, lay.goal[0] - cell_m, lay.size[0])
    for _ in range(tries if n > 1 else 1):
        starts = _pick(west, (sx, sy), n, radii, gap, rng)
        goals = _pick(east, lay.goal, n, radii, gap, rng)
        if starts is None or goals is None:
            continue
        if all(connected(path_free, lay.cell_of(*s), lay.cell_of(*g)) for s, g in zip(starts[1:], goals[1:])):
            poses = [lay.start] + [(x, y, _heading((x, y), g)) for (x, y), g in zip(starts[1:], goals[1:])]
            return poses, goals
    _fail(f"no room for {n} robots with {gap:g} m clearance at this maze's start and goal columns "
          f"in {tries} draws: fewer robots, a sparser maze or a larger arena")


def given(spec: ArenaSpec) -> tuple[list[Pose], list[Point]]:
    return [tuple(float(v) for v in s) for s in spec.starts], [tuple(float(v) for v in g) for g in spec.goals]


def place(spec: ArenaSpec, lay: Layout, radii, gap: float, cell_m: float, tries: int,
          rng: np.random.Generator) -> tuple[list[Pose], list[Point]]:
    """Every robot's start pose (before its jitter) and goal, checked."""
    n = spec.robots
    if spec.placement == "swap":
        starts, goals = swap(n, lay, radii, gap)
    elif spec.placement == "crossing":
        starts, goals = crossing(n, lay, radii, gap)
    elif spec.placement == "maze":
        starts, goals = maze(n, lay, radii, gap, cell_m, tries, rng)
    else:
        starts, goals = given(spec)
        _inside([s[:2] for s in starts], radii, lay.size, 0.0, "starts at")
        _inside(goals, [0.0] * n, lay.size, 0.0, "has its goal at")
        for k, s in enumerate(starts):
            if not lay.free_space(radii[k])[lay.cell_of(s[0], s[1])]:
                _fail(f"robot {k} starts at ({s[0]:.2f}, {s[1]:.2f}), inside or against an obstacle")
    _spaced([s[:2] for s in starts], radii, gap if spec.placement != "given" else 0.0, "start")
    return starts, goals
