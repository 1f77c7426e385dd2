"""Artificial potential fields (Khatib 1986) with a boundary-following local-minimum escape.

The robot descends ``U = U_att + U_rep``: a conic attraction to the goal (constant pull
``k_att``), and Khatib's repulsion ``k_rep (1/d - 1/rho0) / d^2`` from the nearest point of every
obstacle closer than ``rho0`` (each static box, each moving disc, each arena wall). The force sets
the heading; the speed falls with the heading error and with the nearest clearance.

Local minima (the pull and the push cancel, or the robot oscillates in a pocket) are detected
as no new best distance to the goal for ``stuck_s``; the robot then follows the obstacle
boundary (the repulsion rotated by 90°, one side chosen per escape and alternated) until it is
``leave_m`` closer to the goal than where it got stuck, or ``escape_s`` has passed.

What it knows: its exact pose, the goal position, and the nearest points of the obstacles
within ``rho0`` (a local range sensor's view: no map, no obstacle velocities).
"""

from __future__ import annotations

import math

import numpy as np

from bvq.controllers.base import Controller
from bvq.controllers.geometry import (arena_size, border_rects, closest_points, movers_array,
                                      robot_params, vw_to_pwm, world_rects, wrap)


def repulsion(px: float, py: float, pts: np.ndarray, radius: float, rho0: float,
              k_rep: float) -> tuple[np.ndarray, float]:
    """Khatib's repulsive force at ``(px, py)`` from obstacle points, and the smallest gap.

    ``pts`` is ``(n, 3)``: x, y and the obstacle's own radius (0 for box points). Gaps are
    measured from the body surface; inside ``1 cm`` they are clamped to keep the force finite.
    """
    if len(pts) == 0:
        return np.zeros(2), math.inf
    dx = px - pts[:, 0]
    dy = py - pts[:, 1]
    centre = np.hypot(dx, dy)
    gap = np.maximum(centre - pts[:, 2] - radius, 0.01)
    act = gap < rho0
    mag = np.where(act, k_rep * (1.0 / gap - 1.0 / rho0) / gap**2, 0.0)
    ux = dx / np.maximum(centre, 1e-9)
    uy = dy / np.maximum(centre, 1e-9)
    return np.array([(mag * ux).sum(), (mag * uy).sum()]), float(gap.min())


def attraction(px: float, py: float, gx: float, gy: float, k_att: float) -> np.ndarray:
    """Conic attraction: constant magnitude ``k_att`` toward the goal (zero at the goal)."""
    d = math.hypot(gx - px, gy - py)
    if d < 1e-9:
        return np.zeros(2)
    return np.array([k_att * (gx - px) / d, k_att * (gy - py) / d])


class PotentialFieldController(Controller):
    name = "potential_fields"
    knows = "exact pose + goal position + nearest obstacle points within 0.35 m (no map, no velocities)"

    def __init__(self, k_att: float = 1.0, k_rep: float = 0.001, rho0: float = 0.35,
                 cruise: float = 0.9, stuck_s: float = 2.0, escape_s: float = 8.0,
                 leave_m: float = 0.10, k_w: float = 4.0):
        self.k_att, self.k_rep, self.rho0 = k_att, k_rep, rho0
        self.cruise, self.stuck_s, self.escape_s, self.leave_m = cruise, stuck_s, escape_s, leave_m
        self.k_w = k_w

    def reset(self, world) -> None:
        self.p = robot_params(world)
        self.dt = float(world.cfg.dt_s)
        self.rects = np.vstack([world_rects(world), border_rects(arena_size(world))])
        self.best = math.inf
        self.best_tick = 0
        self.tick = 0
        self.escape_until = -1
        self.escape_from = math.inf
        self.side = 1.0
        self.max_pts = 0
        self.trap = -1

    def _nearest_box(self, x: float, y: float) -> int:
        cp = closest_points(x, y, self.rects)
        return int(np.argmin(np.hypot(cp[:, 0] - x, cp[:, 1] - y)))

    def _points(self, world, x: float, y: float) -> np.ndarray:
        cp = closest_points(x, y, self.rects)
        near = np.hypot(cp[:, 0] - x, cp[:, 1] - y) < self.rho0 + self.p.radius_m
        pts = np.column_stack([cp[near], np.zeros(int(near.sum()))])
        m = movers_array(world)
        if len(m):
            pts = np.vstack([pts, m[:, [0, 1, 4]]])
        self.max_pts = max(self.max_pts, len(pts))
        return pts

    def act(self, world, sensing) -> tuple[float, float]:
        x, y, th = world.pose
        gx, gy = world.goal[:2]
        self.tick += 1
        dist = math.hypot(gx - x, gy - y)
        if dist < self.best - 0.02:
            self.best, self.best_tick = dist, self.tick
        f_rep, gap = repulsion(x, y, self._points(world, x, y), self.p.radius_m, self.rho0, self.k_rep)
        f_att = attraction(x, y, gx, gy, self.k_att)
        escaping = self.tick < self.escape_until
        if escaping and dist < self.escape_from - self.leave_m:
            self.escape_until = -1
            escaping = False
            self.best, self.best_tick = dist, self.tick
        if not escaping and (self.tick - self.best_tick) * self.dt > self.stuck_s:
            self.escape_until = self.tick + int(self.escape_s / self.dt)
            self.best_tick = self.tick
            self.trap = self._nearest_box(x, y)
            if dist > self.escape_from - self.leave_m:
                self.side = -self.side  # stuck again where the last escape began: try the other way
            else:
                # a new trap: go round the box in the direction that points more at the goal
                bx, by = closest_points(x, y, self.rects[self.trap:self.trap + 1])[0]
                n = np.array([x - bx, y - by]) / max(math.hypot(x - bx, y - by), 1e-9)
                tangent = np.array([-n[1], n[0]])
                self.side = 1.0 if float(np.dot(tangent, f_att)) >= 0.0 else -1.0
            self.escape_from = min(self.escape_from, dist) if math.isfinite(self.escape_from) else dist
            escaping = True
        if escaping:
            # follow the boundary of the box that trapped us: tangent at its closest point,
            # a spring holding a 12 cm gap, and half the usual repulsion from everything else
            if self.trap < 0:
                self.trap = self._nearest_box(x, y)
            bx, by = closest_points(x, y, self.rects[self.trap:self.trap + 1])[0]
            d = math.hypot(x - bx, y - by)
            n = np.array([x - bx, y - by]) / max(d, 1e-9)
            tangent = np.array([-n[1], n[0]]) * self.side
            hold = n * max(-0.8, min(0.8, 6.0 * (0.12 - (d - self.p.radius_m))))
            force = tangent + hold + 0.5 * f_rep
        else:
            self.trap = -1
            force = f_att + f_rep
        heading = math.atan2(force[1], force[0])
        err = wrap(heading - th)
        w_max = 2 * self.p.v_max / self.p.wheelbase_m
        w = max(-w_max, min(w_max, self.k_w * err))
        slow = min(1.0, max(gap, 0.0) / 0.15) if math.isfinite(gap) else 1.0
        v = self.cruise * self.p.v_max * max(math.cos(err), 0.0) * max(slow, 0.2)
        v *= min(1.0, dist / 0.3 + 0.3)
        return vw_to_pwm(v, w, self.p)

    def memory_bytes(self) -> int:
        # gains and escape state (12 float32) + the most obstacle points (x, y, r as float32)
        # that were ever in range at once this episode
        return 12 * 4 + 12 * getattr(self, "max_pts", 0)
