"""A* on a global occupancy grid of the static obstacles, followed by pure pursuit.

What it knows: the full static map (rasterized at ``res_m``), its exact pose and the goal
position. It does not know the moving obstacles; its two IR sensors only trigger a short
stop-and-turn reflex when something is closer than ``reflex_m`` in front (so a mover is not
rammed head-on). It replans from the current pose when it has not moved for ``stuck_s``.

Memory (what an MCU implementation would need): the map at one bit per cell, the search's
g-cost (4 B) and parent direction (1 B) and closed bit per cell, and the waypoints (2×int16).
"""

from __future__ import annotations

import math

import numpy as np

from bvq.controllers.base import Controller
from bvq.controllers.geometry import arena_size, robot_params, vw_to_pwm, world_rects, wrap
from bvq.controllers.planning import astar, nearest_free, rasterize, shortcut


class AStarController(Controller):
    name = "astar"
    knows = "global static map + exact pose + goal position (IR only for a stop reflex)"

    def __init__(self, res_m: float = 0.05, margin_m: float = 0.03, lookahead_m: float = 0.22,
                 cruise: float = 0.9, reflex_m: float = 0.10, stuck_s: float = 2.5):
        self.res_m = res_m
        self.margin_m = margin_m
        self.lookahead_m = lookahead_m
        self.cruise = cruise
        self.reflex_m = reflex_m
        self.stuck_s = stuck_s
        self.grid: np.ndarray | None = None
        self.path: np.ndarray = np.zeros((0, 2))

    # --- planning -------------------------------------------------------------------------
    def _cell(self, x: float, y: float) -> tuple[int, int]:
        n = self.grid.shape[0]
        return (min(max(int(y / self.res_m), 0), n - 1), min(max(int(x / self.res_m), 0), n - 1))

    def _plan(self, world) -> None:
        p = robot_params(world)
        rects = world_rects(world)
        arena = arena_size(world)
        x, y, _ = world.pose
        gx, gy = world.goal[:2]
        # Inflate by the body radius plus a margin; a corridor exactly one diameter wide closes
        # at that inflation, so fall back to thinner inflations rather than giving up.
        path = None
        for infl in (p.radius_m + self.margin_m, p.radius_m, 0.8 * p.radius_m, 0.5 * p.radius_m):
            self.grid = rasterize(rects, arena, self.res_m, infl)
            s = nearest_free(self.grid, self._cell(x, y))
            g = nearest_free(self.grid, self._cell(gx, gy))
            path = astar(self.grid, s, g)
            if path is not None:
                path = shortcut(self.grid, path)
                break
        if path is None or len(path) < 2:  # no route, or already in the goal's cell: straight at it
            # (a replan in the goal's cell happens when the board has not yet stopped there)
            self.path = np.array([[x, y], [gx, gy]])
            return
        pts = [((c + 0.5) * self.res_m, (r + 0.5) * self.res_m) for r, c in path]
        pts[0] = (x, y)
        pts[-1] = (gx, gy)
        self.path = np.asarray(pts, float)

    def reset(self, world) -> None:
        self.p = robot_params(world)
        self.dt = float(world.cfg.dt_s)
        self.seg = 0
        self.reflex_ticks = 0
        self.reflex_dir = 1.0
        self.anchor = (world.pose[0], world.pose[1], 0)
        self.tick = 0
        self._plan(world)

    # --- following ------------------------------------------------------------------------
    def _target(self, x: float, y: float) -> tuple[float, float]:
        """Pure-pursuit target: the point ``lookahead_m`` beyond our projection on the path."""
        P = self.path
        # advance the current segment while we are past its end
        while self.seg < len(P) - 2:
            a, b = P[self.seg], P[self.seg + 1]
            ab = b - a
            t = np.dot([x - a[0], y - a[1]], ab) / max(np.dot(ab, ab), 1e-12)
            if t < 1.0:
                break
            self.seg += 1
        a, b = P[self.seg], P[self.seg + 1]
        ab = b - a
        L = float(np.hypot(*ab))
        t = np.clip(np.dot([x - a[0], y - a[1]], ab) / max(L * L, 1e-12), 0.0, 1.0)
        remaining = self.lookahead_m
        s = t * L
        i = self.seg
        while True:
            a, b = P[i], P[i + 1]
            L = float(np.hypot(*(b - a)))
            if s + remaining <= L or i == len(P) - 2:
                u = min((s + remaining) / max(L, 1e-12), 1.0)
                return float(a[0] + u * (b[0] - a[0])), float(a[1] + u * (b[1] - a[1]))
            remaining -= L - s
            s = 0.0
            i += 1

    def act(self, world, sensing) -> tuple[float, float]:
        x, y, th = world.pose
        self.tick += 1
        # replan when stuck (pushed by a mover, or wedged on a corner)
        ax, ay, at = self.anchor
        if math.hypot(x - ax, y - ay) > 0.05:
            self.anchor = (x, y, self.tick)
        elif (self.tick - at) * self.dt > self.stuck_s:
            self.anchor = (x, y, self.tick)
            self._plan(world)
            self.seg = 0
        # IR stop-and-turn reflex
        rl, rr = sensing.mm_left / 1000.0, sensing.mm_right / 1000.0  # ADC + LUT, like the BVs
        if self.reflex_ticks > 0:
            self.reflex_ticks -= 1
            return vw_to_pwm(0.0, self.reflex_dir * 2.0, self.p)
        if min(rl, rr) < self.reflex_m:
            self.reflex_dir = -1.0 if rl < rr else 1.0
            self.reflex_ticks = 10
            return vw_to_pwm(-0.05, self.reflex_dir * 2.0, self.p)
        tx, ty = self._target(x, y)
        alpha = wrap(math.atan2(ty - y, tx - x) - th)
        v_max = self.cruise * self.p.v_max
        w_max = 2 * self.p.v_max / self.p.wheelbase_m
        if abs(alpha) > math.radians(50):
            return vw_to_pwm(0.0, math.copysign(0.6 * w_max, alpha), self.p)
        gx, gy = world.goal[:2]
        v = v_max * max(math.cos(alpha), 0.0) * min(1.0, math.hypot(gx - x, gy - y) / 0.3 + 0.3)
        w = 2.0 * max(v, 0.05) * math.sin(alpha) / self.lookahead_m
        return vw_to_pwm(v, max(-w_max, min(w_max, w)), self.p)

    def memory_bytes(self) -> int:
        if self.grid is None:
            return 0
        cells = self.grid.size
        return cells // 8 + cells * 5 + cells // 8 + 4 * len(self.path)
