"""Where the two Sharp sensors look, as rays in the body frame, from the robot profile.

A sensor sits on the rim at ``mount_deg`` (``inset_mm`` behind it) and looks along ``look_deg``.
Its beam is one ray, or a cone of ``cone_rays`` rays spread evenly over ``cone_deg`` around the
look direction, of which the nearest hit is the reading. Each ray starts where its line passes
closest to the body centre (inside the body, ``back`` behind the sensor face), so an obstacle
touching the rim is still hit; distances are measured from the face.
"""

from __future__ import annotations

import math
from typing import NamedTuple


class Ray(NamedTuple):
    ox: float  #: body-frame start of the cast (m)
    oy: float
    dx: float  #: unit direction
    dy: float
    back: float  #: from the start to the sensor face along the ray (m)
    length: float  #: cast length: back + max range


def ray_angles(look_deg: float, beam: str, cone_deg: float, cone_rays: int) -> list[float]:
    """Directions (degrees, body frame) of one sensor's rays.

    >>> ray_angles(15, "ray", 30, 5), ray_angles(15, "cone", 30, 5), ray_angles(15, "cone", 30, 1)
    ([15], [0.0, 7.5, 15.0, 22.5, 30.0], [15])
    """
    if beam == "ray" or cone_rays == 1:
        return [look_deg]
    return [look_deg + cone_deg * (k / (cone_rays - 1) - 0.5) for k in range(cone_rays)]


def sensor_rays(robot, max_range_m: float) -> tuple[tuple[Ray, ...], tuple[Ray, ...]]:
    """(left rays, right rays) of the profile's sensors."""
    s = robot.sensors
    out = []
    for head in (s.left, s.right):
        m = math.radians(head.mount_deg)
        face = (robot.body.radius_mm - head.inset_mm) / 1000.0
        fx, fy = face * math.cos(m), face * math.sin(m)
        rays = []
        for deg in ray_angles(head.look_deg, s.beam, s.cone_deg, s.cone_rays):
            a = math.radians(deg)
            dx, dy = math.cos(a), math.sin(a)
            back = max(0.0, fx * dx + fy * dy)
            rays.append(Ray(fx - dx * back, fy - dy * back, dx, dy, back, max_range_m + back))
        out.append(tuple(rays))
    return out[0], out[1]
