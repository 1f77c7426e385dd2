"""Reactive wall following with goal seeking (a bearing-only Bug-style controller).

Two modes, from the same two forward IR ranges and the goal bearing the BV controllers get:

- GO: turn toward the goal bearing and drive; when either IR reads closer than ``hit_m``,
  switch to FOLLOW with the wall on the side of the closer sensor.
- FOLLOW: hold the wall-side reading at ``ref_m`` with a PD law; turn away on the spot when both
  sensors see a wall ahead; arc toward the wall when its reading is lost (convex corner).
  Leave for GO once the goal lies on the open side (or ahead), both sensors read farther than
  ``clear_m``, and at least ``min_follow_s`` has passed; after ``max_follow_s`` the wall side
  flips (so a robot circling an island gets out).

What it knows: the two IR ranges and the goal bearing, like the BVs: no pose, no map.
"""

from __future__ import annotations

import math

from bvq.controllers.base import Controller
from bvq.controllers.geometry import robot_params, vw_to_pwm


def bearing_rad(sensing) -> float:
    """Relative goal bearing (radians, counter-clockwise positive, in ``[-pi, pi)``)."""
    b = int(sensing.bearing) & 0xFFFF
    a = b * (2 * math.pi / 65536.0)
    return a - 2 * math.pi if a >= math.pi else a


class WallFollowController(Controller):
    name = "wall_follow"
    knows = "two IR ranges + goal bearing (no pose, no map)"

    def __init__(self, hit_m: float = 0.22, ref_m: float = 0.20, clear_m: float = 0.40,
                 front_m: float = 0.14, lost_m: float = 0.45, kp: float = 6.0, kd: float = 0.4,
                 cruise: float = 0.8, min_follow_s: float = 1.0, max_follow_s: float = 25.0,
                 lost_s: float = 4.0):
        self.hit_m, self.ref_m, self.clear_m, self.front_m, self.lost_m = hit_m, ref_m, clear_m, front_m, lost_m
        self.kp, self.kd, self.cruise = kp, kd, cruise
        self.min_follow_s, self.max_follow_s, self.lost_s = min_follow_s, max_follow_s, lost_s

    def reset(self, world) -> None:
        self.p = robot_params(world)
        self.dt = float(world.cfg.dt_s)
        self.mode = "go"
        self.side = 1.0  # +1: wall on the left, -1: wall on the right
        self.t_follow = 0.0
        self.prev_err = 0.0
        self.t_lost = 0.0

    def act(self, world, sensing) -> tuple[float, float]:
        rl, rr = sensing.mm_left / 1000.0, sensing.mm_right / 1000.0  # what the ADC + LUT say
        b = bearing_rad(sensing)
        v_max = self.cruise * self.p.v_max
        w_max = 2 * self.p.v_max / self.p.wheelbase_m
        if self.mode == "go":
            if min(rl, rr) < self.hit_m:
                self.mode = "follow"
                self.side = 1.0 if rl < rr else -1.0
                self.t_follow = 0.0
                self.prev_err = 0.0
            else:
                w = max(-w_max, min(w_max, 3.0 * b))
                v = v_max * max(math.cos(b), 0.0)
                return vw_to_pwm(v, w, self.p)
        # FOLLOW
        self.t_follow += self.dt
        if self.t_follow > self.max_follow_s:
            self.side = -self.side
            self.t_follow = 0.0
        wall = rl if self.side > 0 else rr
        goal_open = (b * self.side) <= math.radians(20)  # goal ahead or on the side away from the wall
        if self.t_follow > self.min_follow_s and goal_open and min(rl, rr) > self.clear_m:
            self.mode = "go"
            return vw_to_pwm(v_max * 0.5, 0.0, self.p)
        if min(rl, rr) < self.front_m:
            # blocked ahead: turn on the spot away from the wall
            return vw_to_pwm(0.0, -self.side * 0.7 * w_max, self.p)
        if wall > self.lost_m:
            # lost the wall (convex corner): arc toward it on a ~0.25 m radius; give up after
            # ``lost_s`` and seek the goal again
            self.t_lost += self.dt
            if self.t_lost > self.lost_s:
                self.mode = "go"
                self.t_lost = 0.0
            return vw_to_pwm(0.6 * v_max, self.side * 0.6 * v_max / 0.25, self.p)
        self.t_lost = 0.0
        err = wall - self.ref_m  # >0: too far, turn toward the wall
        derr = (err - self.prev_err) / self.dt
        self.prev_err = err
        w = self.side * (self.kp * err + self.kd * derr)
        w = max(-w_max, min(w_max, w))
        v = v_max * max(0.3, 1.0 - abs(w) / w_max)
        return vw_to_pwm(v, w, self.p)

    def memory_bytes(self) -> int:
        # mode, side, follow timer, previous error, 9 float32 gains/thresholds
        return 4 * 13
