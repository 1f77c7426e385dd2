"""Controller names used in experiment plans, and how to build each one."""

from __future__ import annotations

from bvq.boards import target_of
from bvq.controllers.astar import AStarController
from bvq.controllers.base import Controller
from bvq.controllers.calibrated import Calibrated
from bvq.controllers.classical_bv import BVGains, ClassicalBV
from bvq.controllers.dwa import DWAController
from bvq.controllers.potential_fields import PotentialFieldController
from bvq.controllers.qbv import QBV
from bvq.controllers.wall_follow import WallFollowController
from bvq.errors import BvqError
from bvq.pipeline.spec import build_pipeline
from bvq.robot import DEFAULT as DEFAULT_ROBOT
from bvq.robot import RobotProfile

#: display names for reports
LABELS = {
    "classical_bv": "Classical BV",
    "qbv_float": "Q-BV (float)",
    "qbv_int8": "Q-BV (int8)",
    "wall_follow": "Wall following",
    "astar": "A*",
    "potential_fields": "Potential fields",
    "dwa": "DWA",
}

#: the classical BV through a learned policy's calibration (the online study's; no plan lists it)
CALIBRATED_BV = "classical_bv_calibrated"
NEEDS_POLICY = ("qbv_float", "qbv_int8", CALIBRATED_BV)


def make_controller(name: str, policy=None, robot: RobotProfile = DEFAULT_ROBOT,
                    gains: dict | None = None) -> Controller:
    """A fresh controller; the Q-BVs need the trained :class:`~bvq.pipeline.policy.Policy`.
    ``gains`` (the classical BV's only) replace its tuned ones: the geometry study re-tunes them."""
    if gains is not None and name != "classical_bv":
        raise BvqError(f"controller {name} takes no gains (only classical_bv does)")
    if name == "classical_bv":
        return ClassicalBV(BVGains(**gains)) if gains is not None else ClassicalBV()
    if name in NEEDS_POLICY and policy is None:
        raise BvqError(f"controller {name} needs a trained policy")
    if name == CALIBRATED_BV:  # the calibration a board learned (its policy's training.online)
        return Calibrated(ClassicalBV(), policy.training.get("online", {}))
    if name in NEEDS_POLICY:
        return QBV.from_policy(policy, quantized=(name == "qbv_int8"), target=robot.board.name, robot=robot)
    if name == "wall_follow":
        return WallFollowController()
    if name == "astar":
        return AStarController()
    if name == "potential_fields":
        return PotentialFieldController()
    if name == "dwa":
        return DWAController()
    raise BvqError(f"unknown controller {name!r} (choose from {', '.join(LABELS)})")


def controller_in_world(name: str, policy, cfg, robot: RobotProfile = DEFAULT_ROBOT, gains: dict | None = None):
    """``(controller, world)``: the world simulates ``robot`` and senses through the policy's
    pipeline (its state encoder), or the default pipeline for the controllers without one."""
    from bvq.sim.world import World  # deferred: pymunk; `bvq --help` reads this module's names

    return make_controller(name, policy, robot, gains), World(cfg, pipeline=pipeline_for(policy, robot), robot=robot)


def pipeline_for(policy, robot: RobotProfile):
    """The policy's pipeline (its state encoder) on the robot's board, or the default pipeline
    for the controllers without a policy."""
    t = target_of(robot.board.name)
    return policy.pipeline(t) if policy is not None else build_pipeline(target=t)


def controllers_in_arena(name: str, policy, cfg, spec, profiles=(), gains: dict | None = None):
    """``(controllers, arena)``: one ``name`` controller per robot of an arena
    (:class:`bvq.sim.arena.Arena`), each robot sensing through :func:`pipeline_for` its profile."""
    from bvq.sim.arena import Arena, profiles_for  # deferred: pymunk, as in controller_in_world

    robots = profiles_for(spec.robots, profiles)
    return ([make_controller(name, policy, p, gains) for p in robots],
            Arena(cfg, spec, robots, [pipeline_for(policy, p) for p in robots]))
