"""One seeded episode of several robots in one arena (:class:`bvq.sim.arena.Arena`), each robot
driven by its own controller, and each robot's metrics.

Every tick each robot that is still out decides on what it senses; a robot is out until it
arrives (its board's stop, or the true one: ``cfg.bearing``) or its world's step cap passes, and
then it stands still (duty 0) where it stopped, an obstacle to the others. The episode ends when
every robot is in. A robot's metrics are taken when it comes in: success (it stopped inside its
goal zone), its contact events split into robot-robot ones and the rest (walls, obstacles), its
path, time and ticks. With one robot the loop is :func:`bvq.controllers.episode.run_episode`'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

from bvq.controllers.base import Controller

STOP = (0.0, 0.0)


@dataclass
class RobotResult:
    success: bool
    collisions: int  #: every contact event of this robot
    robot_contacts: int  #: of those, with another robot
    path_length_m: float
    time_s: float
    steps: int
    trajectory: list[tuple[float, float, float]] = field(default_factory=list)

    @property
    def wall_contacts(self) -> int:
        """Contact events with walls, obstacles and movers (everything but robots)."""
        return self.collisions - self.robot_contacts


#: ``observe(arena, sensings, duties, out)`` once a tick, after the decisions and before the physics
Observer = Callable[[object, list, list, list[bool]], None]


def _result(arena, k: int, record: bool, poses) -> RobotResult:
    w = arena.worlds[k]
    return RobotResult(bool(w.success), int(w.collisions), int(arena.robot_contacts[k]), float(w.path_length),
                       float(w.time_s), int(w.steps), list(poses) if record else [])


def run_arena_episode(arena, controllers: Sequence[Controller], seed: int, layout_seed: int | None = None,
                      record: bool = False, observe: Observer | None = None) -> list[RobotResult]:
    """Reset ``arena`` with the seeds and drive robot ``k`` with ``controllers[k]`` until every
    robot is in; returns each robot's :class:`RobotResult`."""
    worlds = arena.worlds
    if len(controllers) != len(worlds):
        raise ValueError(f"{len(controllers)} controllers for {len(worlds)} robots")
    sensings = arena.reset(seed, layout_seed)
    for c, w in zip(controllers, worlds):
        c.reset(w)
    n = len(worlds)
    poses = [[w.pose] for w in worlds]
    results: list[RobotResult | None] = [None] * n
    for k, w in enumerate(worlds):
        if w.reached:
            results[k] = _result(arena, k, record, poses[k])
    while any(r is None for r in results):
        out = [r is None for r in results]
        duties = [controllers[k].act(worlds[k], sensings[k]) if out[k] else STOP for k in range(n)]
        if observe is not None:
            observe(arena, sensings, duties, out)
        arena.step(duties)
        sensings = arena.sense()
        for k, w in enumerate(worlds):
            if out[k]:
                poses[k].append(w.pose)
                if w.reached or w.steps >= w.max_steps:
                    results[k] = _result(arena, k, record, poses[k])
    return results
