"""Small numeric helpers the geometric baselines share: drive kinematics, distances to boxes.

Kept free of world objects except :func:`robot_params` / :func:`world_rects`, the two adapters
that read what a controller is allowed to know from the world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DriveParams:
    v_max: float  #: m/s at PWM 1.0 on both wheels
    wheelbase_m: float  #: the distance between the wheels' contact points
    radius_m: float  #: robot body radius


def robot_params(world) -> DriveParams:
    """Drive parameters from the world's robot profile."""
    r = world.robot
    return DriveParams(float(r.drive.max_speed_mps), r.wheelbase_m, r.radius_m)


def world_rects(world) -> np.ndarray:
    """Static obstacles (walls excluded) as an ``(n, 4)`` array of ``(x0, y0, x1, y1)``."""
    return np.asarray(world.layout.rects, dtype=float).reshape(-1, 4)


def arena_size(world) -> float:
    return float(world.layout.size[0])


def vw_to_pwm(v: float, w: float, p: DriveParams) -> tuple[float, float]:
    """Wheel PWM fractions for a body speed ``v`` (m/s) and turn rate ``w`` (rad/s).

    When a wheel would saturate, both are scaled together so the turn radius is kept.
    """
    vl = v - w * p.wheelbase_m / 2
    vr = v + w * p.wheelbase_m / 2
    left, right = vl / p.v_max, vr / p.v_max
    m = max(abs(left), abs(right), 1.0)
    return left / m, right / m


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def box_distance(px: np.ndarray, py: np.ndarray, rects: np.ndarray) -> np.ndarray:
    """Distance from points (any shape) to each box: result shape ``px.shape + (n_boxes,)``.

    Zero inside a box.
    """
    px = np.asarray(px, float)[..., None]
    py = np.asarray(py, float)[..., None]
    dx = np.maximum(np.maximum(rects[:, 0] - px, 0.0), px - rects[:, 2])
    dy = np.maximum(np.maximum(rects[:, 1] - py, 0.0), py - rects[:, 3])
    return np.hypot(dx, dy)


def closest_points(x: float, y: float, rects: np.ndarray) -> np.ndarray:
    """Closest point of every box to ``(x, y)``: ``(n, 2)``."""
    cx = np.clip(x, rects[:, 0], rects[:, 2])
    cy = np.clip(y, rects[:, 1], rects[:, 3])
    return np.stack([cx, cy], axis=1)


def border_rects(arena_m: float, t: float = 1.0) -> np.ndarray:
    """The arena walls as four boxes just outside ``[0, arena_m]^2``."""
    a = arena_m
    return np.array([[-t, -t, a + t, 0.0], [-t, a, a + t, a + t], [-t, -t, 0.0, a + t], [a, -t, a + t, a + t]])


def movers_array(world) -> np.ndarray:
    """Moving discs as ``(n, 5)``: x, y, vx, vy, radius (empty when there are none)."""
    m = getattr(world, "movers", None) or []
    return np.asarray([tuple(t)[:5] for t in m], dtype=float).reshape(-1, 5)
