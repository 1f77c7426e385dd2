"""The read-only views of a :class:`~bvq.sim.world.World` for controllers, drawings and analysis:
its pose and speeds, the wheels, the board's estimate against the truth, the movers, the contact,
the goal zone and the sensors' rays. A base class of ``World``, which holds the state they read;
none of them changes it, and the per-tick path uses none of them."""

from __future__ import annotations

import math


class WorldViews:
    """What a ``World`` shows of itself (see the module docstring)."""

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, theta) with theta wrapped to [-pi, pi]."""
        return self._x, self._y, math.remainder(self._th, math.tau)

    @property
    def velocity(self) -> tuple[float, float]:
        """(forward speed m/s, yaw rate rad/s) of the body after the last tick's contacts."""
        vx, vy = self.body.velocity
        return vx * math.cos(self._th) + vy * math.sin(self._th), self.body.angular_velocity

    @property
    def wheel_speeds(self) -> tuple[float, float]:
        """Commanded-and-filtered wheel rim speeds (m/s): the motor model's state (what the
        wheels would do on a free floor; against a wall the chassis lags behind)."""
        return self._vl, self._vr

    @property
    def wheel_duty(self) -> tuple[float, float]:
        """PWM fractions (left, right) the last tick was driven with, after clamping to [-1, 1]."""
        return self._duty_l, self._duty_r

    @property
    def wheel_omega(self) -> tuple[float, float]:
        """Each wheel's angular speed (rad/s) from the chassis' actual motion after the last tick
        (rolling without slip): near 0 while the robot pushes against a wall."""
        v, w = self.velocity
        half = 0.5 * self._wheelbase_m * w
        inv = 1000.0 / self.robot.drive.wheel_radius_mm
        return (v - half) * inv, (v + half) * inv

    @property
    def movers(self) -> list[tuple[float, float, float, float, float]]:
        """Moving discs as (x, y, vx, vy, radius)."""
        return self._movers.view()

    @property
    def estimated_pose(self) -> tuple[float, float, float]:
        """The board's odometric pose in the world frame (x, y in m, theta in [-pi, pi])."""
        sx, sy, th = self._start
        ox, oy, oth = self.board.odo.x / 256000.0, self.board.odo.y / 256000.0, self.board.odo.th * math.tau / 2**32
        c, s = math.cos(th), math.sin(th)
        return sx + c * ox - s * oy, sy + s * ox + c * oy, math.remainder(th + oth, math.tau)

    @property
    def odometry_error_m(self) -> float:
        """How far the board's estimate of its position is from the truth."""
        ex, ey, _ = self.estimated_pose
        return math.hypot(ex - self._x, ey - self._y)

    @property
    def mover_bounces(self) -> int:
        """Elastic bounces of movers off walls, obstacles and each other this episode."""
        return self._movers.bounces

    @property
    def contact(self) -> bool:
        return self._active > 0

    def in_goal_zone(self) -> bool:
        """Is the robot truly within the goal radius now (the learning target, bvq.sim.decision)?"""
        return (self._x - self._gx) ** 2 + (self._y - self._gy) ** 2 <= self._goal_r2

    def sensor_rays(self) -> tuple[tuple[tuple[float, float], tuple[float, float]], ...]:
        """Body-frame ((x, y) of the sensor face, unit look direction (dx, dy)) of every ray, the
        left sensor's rays first, then the right's: for drawing beams (ranges start at the face).
        These are the simulated body's rays: a ``reality`` mount error turns them."""
        return tuple(((r.ox + r.dx * r.back, r.oy + r.dy * r.back), (r.dx, r.dy))
                     for side in self._sharps.rays for r in side)
