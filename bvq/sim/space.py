"""The pymunk bodies of one episode: the arena's walls and obstacles, and the robot's chassis
with the wheels' grip on the floor. Built anew at every :meth:`bvq.sim.world.World.reset`.
"""

from __future__ import annotations

import pymunk

from bvq.robot import RobotProfile
from bvq.sim.config import SimConfig
from bvq.sim.maze import Layout
from bvq.sim.movers import CAT_MOVER, CT_STATIC

# pymunk collision types and ray-filter categories (the movers' are bvq.sim.movers')
CT_ROBOT = 1
CAT_ROBOT, CAT_STATIC = 0b001, 0b010
RAY_FILTER = pymunk.ShapeFilter(categories=CAT_ROBOT, mask=CAT_STATIC | CAT_MOVER)

WALL_THICKNESS_M = 0.2
COLLISION_SLOP_M = 0.001  #: pymunk's allowed overlap (its default 0.1 is meant for pixels)
GRAVITY = 9.81


def ray_filter(group: int = 0) -> pymunk.ShapeFilter:
    """What a robot's rays hit: walls, obstacles and movers; with a ``group`` (several robots in
    one space, :mod:`bvq.sim.arena`) also every robot's body but the one in that group."""
    if not group:
        return RAY_FILTER
    return pymunk.ShapeFilter(group=group, categories=CAT_ROBOT, mask=CAT_STATIC | CAT_MOVER | CAT_ROBOT)


def arena(cfg: SimConfig, lay: Layout) -> pymunk.Space:
    """A space holding the layout's obstacles and four walls just outside its edges."""
    space = pymunk.Space()
    space.iterations = cfg.physics_iterations
    space.collision_slop = COLLISION_SLOP_M
    w, h = lay.size
    t = WALL_THICKNESS_M
    statics = [(-t, -t, w + t, 0.0), (-t, h, w + t, h + t), (-t, 0.0, 0.0, h), (w, 0.0, w + t, h)] + list(lay.rects)
    shapes = []
    for x0, y0, x1, y1 in statics:
        p = pymunk.Poly(space.static_body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        p.friction = 1.0
        p.elasticity = 1.0
        p.collision_type = CT_STATIC
        p.filter = pymunk.ShapeFilter(categories=CAT_STATIC)
        shapes.append(p)
    space.add(*shapes)
    return space


def robot_body(space: pymunk.Space, cfg: SimConfig, robot: RobotProfile,
               pose: tuple[float, float, float], group: int = 0) -> tuple[pymunk.Body, pymunk.Circle, pymunk.Body]:
    """The chassis (a disc) at ``pose`` and the kinematic body its wheels follow: (body, shape,
    control body).

    The wheels drive the body through the floor: the control body carries the commanded
    velocity and two velocity constraints (no position bias) pull the chassis along with at most
    the traction force / torque, so contacts can stop or deflect it. The traction is the floor's
    ``ground_friction`` times this robot's ``reality.floor_friction_scale`` (x 1.0 is exact).
    ``group`` is the body's shape-filter group (:func:`ray_filter`; 0: none)."""
    body_r, mass = robot.radius_m, robot.body.mass_kg
    x, y, th = pose
    body = pymunk.Body(mass, pymunk.moment_for_circle(mass, 0.0, body_r))
    body.position, body.angle = (x, y), th
    shape = pymunk.Circle(body, body_r)
    surf = cfg.surface
    shape.friction = surf.slide_friction if cfg.contact == "slide" else surf.stick_friction
    shape.elasticity = 0.0
    shape.collision_type = CT_ROBOT
    shape.filter = pymunk.ShapeFilter(group=group, categories=CAT_ROBOT)
    ctrl = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    ctrl.position, ctrl.angle = (x, y), th
    traction = surf.ground_friction * cfg.reality.floor_friction_scale * mass * GRAVITY
    pivot = pymunk.PivotJoint(ctrl, body, (0.0, 0.0), (0.0, 0.0))
    pivot.max_bias = 0.0
    pivot.max_force = traction
    gear = pymunk.GearJoint(ctrl, body, 0.0, 1.0)
    gear.max_bias = 0.0
    gear.max_force = traction * robot.wheelbase_m / 2.0
    space.add(body, shape, ctrl, pivot, gear)
    return body, shape, ctrl
