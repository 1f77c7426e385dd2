"""Moving obstacles: discs on a random-waypoint model, elastic against walls, obstacles and each other.

Each disc heads in a straight line at constant speed for a waypoint drawn from the free space
that fits it, and draws the next on arrival. Bounces are exact reflections done in the collision
callbacks (the solver's restitution over several contact steps would not keep the speed); after
one, a new waypoint ahead of the reflected velocity is taken (8 draws), else the reflection stands
for 1 s. A disc has 1000 kg and does not yield to the robot: a cart, a walking person.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import pymunk

from bvq.errors import BvqError

MOVER_MASS_KG = 1000.0
CT_STATIC, CT_MOVER = 2, 3
CAT_MOVER = 0b100


class Movers:
    """The discs of one episode: placed at ``reset``, moved every tick by ``move``."""

    def __init__(self, cfg, dt: float):
        self.cfg, self.dt = cfg, dt
        self.radius = cfg.diameter_m / 2.0
        self._free: tuple[int, list] | None = None  #: (id of the layout, free points) cache
        self.bodies: list[pymunk.Body] = []

    def reset(self, space: pymunk.Space, layout, uniform: Callable[[], float], gen_ok: Callable[[], bool]) -> None:
        """Place ``cfg.count`` discs (from the episode's generator) and hook their collisions."""
        self.space, self.uniform = space, uniform
        self.bodies, self.legs, self.index = [], [], {}
        self.bounced: set[int] = set()
        self.bounces = 0  #: elastic bounces off walls, obstacles and each other
        if self.cfg.count == 0:
            return
        for i, (px, py) in enumerate(self._places(layout)):
            b = pymunk.Body(MOVER_MASS_KG, float("inf"))
            b.position = (px, py)
            c = pymunk.Circle(b, self.radius)
            c.friction, c.elasticity, c.collision_type = 0.0, 1.0, CT_MOVER
            c.filter = pymunk.ShapeFilter(categories=CAT_MOVER)
            space.add(b, c)
            self.bodies.append(b)
            self.legs.append(0)
            self.index[c] = i
            self._retarget(i, False)
        space.on_collision(CT_MOVER, CT_STATIC, begin=lambda arb, s, d: self._wall(arb) if gen_ok() else None)
        space.on_collision(CT_MOVER, CT_MOVER, begin=lambda arb, s, d: self._pair(arb) if gen_ok() else None)

    def _points(self, layout) -> list:
        key = id(layout)
        if self._free is None or self._free[0] != key:
            free = layout.free_space(self.radius + 0.01)
            iy, ix = np.nonzero(free)
            res = layout.grid_res_m
            self._free = (key, list(zip(((ix + 0.5) * res).tolist(), ((iy + 0.5) * res).tolist())), layout)
        return self._free[1]

    def _places(self, layout) -> list[tuple[float, float]]:
        d = self.cfg
        pts = self.pts = self._points(layout)
        if not pts:
            raise BvqError("config: dynamic: no free space for a moving disc in this layout")
        (sx, sy, _), (gx, gy) = layout.start, layout.goal
        clear2, sep2 = d.spawn_clear_m**2, (2 * self.radius + 0.05) ** 2
        placed: list[tuple[float, float]] = []
        for _ in range(200 * d.count):
            if len(placed) == d.count:
                break
            px, py = pts[int(self.uniform() * len(pts))]
            if (px - sx) ** 2 + (py - sy) ** 2 < clear2 or (px - gx) ** 2 + (py - gy) ** 2 < clear2:
                continue
            if any((px - qx) ** 2 + (py - qy) ** 2 < sep2 for qx, qy in placed):
                continue
            placed.append((px, py))
        if len(placed) < d.count:
            raise BvqError(f"config: dynamic.count {d.count}: no room to place that many discs in this layout")
        return placed

    def _retarget(self, i: int, keep_heading: bool) -> None:
        b = self.bodies[i]
        px, py = b.position
        speed = self.cfg.speed_mps
        vx, vy = b.velocity
        for _ in range(8):
            wx, wy = self.pts[int(self.uniform() * len(self.pts))]
            dx, dy = wx - px, wy - py
            dist = math.hypot(dx, dy)
            if dist < 1e-6:
                continue
            if keep_heading and dx * vx + dy * vy <= 0.0:
                continue
            b.velocity = (speed * dx / dist, speed * dy / dist)
            self.legs[i] = max(1, int(math.ceil(dist / (speed * self.dt)))) if speed > 0 else 1 << 30
            return
        n = math.hypot(vx, vy)
        if n > 1e-9:
            b.velocity = (speed * vx / n, speed * vy / n)
        self.legs[i] = max(1, int(round(1.0 / self.dt)))

    def move(self) -> None:
        """One tick: a disc that bounced or reached its waypoint heads somewhere new."""
        bounced, legs = self.bounced, self.legs
        for i in range(len(legs)):
            if i in bounced:
                self._retarget(i, True)
            else:
                legs[i] -= 1
                if legs[i] <= 0:
                    self._retarget(i, False)
        if bounced:
            bounced.clear()

    def _wall(self, arb) -> None:
        """v' = v - 2 (v.n) n against a wall or obstacle, exactly."""
        arb.process_collision = False
        a, b = arb.shapes
        n = arb.normal  # points from shape a to shape b
        nx, ny = (n.x, n.y) if a.collision_type == CT_MOVER else (-n.x, -n.y)
        mover = a if a.collision_type == CT_MOVER else b
        vx, vy = mover.body.velocity
        vn = vx * nx + vy * ny
        if vn > 0.0:  # moving into the surface
            mover.body.velocity = (vx - 2.0 * vn * nx, vy - 2.0 * vn * ny)
            self.bounces += 1
        self.bounced.add(self.index[mover])

    def _pair(self, arb) -> None:
        """Equal masses, elastic: the discs swap their velocity components along the line of centres."""
        arb.process_collision = False
        a, b = arb.shapes
        pa, pb = a.body.position, b.body.position
        dx, dy = pb.x - pa.x, pb.y - pa.y
        dist = math.hypot(dx, dy)
        if dist < 1e-12:
            return
        nx, ny = dx / dist, dy / dist
        va, vb = a.body.velocity, b.body.velocity
        rel = (va.x - vb.x) * nx + (va.y - vb.y) * ny
        if rel > 0.0:  # approaching
            a.body.velocity = (va.x - rel * nx, va.y - rel * ny)
            b.body.velocity = (vb.x + rel * nx, vb.y + rel * ny)
            self.bounces += 1
        self.bounced.add(self.index[a])
        self.bounced.add(self.index[b])

    def view(self) -> list[tuple[float, float, float, float, float]]:
        """Moving discs as (x, y, vx, vy, radius)."""
        return [(b.position[0], b.position[1], b.velocity[0], b.velocity[1], self.radius) for b in self.bodies]
