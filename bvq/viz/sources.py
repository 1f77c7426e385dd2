"""Where a watchable episode comes from: a simulated episode (any controller, the Q-BV as the
robot runs it by default), a HIL run (the same recorder wrapped around the board's controller)
or a ``bvq monitor`` CSV log.

The recorder wraps a controller instead of changing :func:`run_episode`: it sees the world and
the sensing just before each decision and the decision itself, which is all a frame draws.
"""

from __future__ import annotations

import math
import os
from typing import Callable

from bvq.controllers.base import Controller
from bvq.controllers.episode import run_episode
from bvq.errors import BvqError
from bvq.pipeline.reference import FLAG_CONTACT, Decision
from bvq.sim.world import BAM_PER_RAD, World
from bvq.telemetry.csvlog import read_log
from bvq.viz.scene import Frame, Recording, Scene

POSE_COLUMNS = ("x_mm", "y_mm", "heading")  #: a log's pose, when it has one; heading as a binary angle


def _last_decision(controller) -> Decision | None:
    return getattr(controller, "last", None)


def _contact_points(world: World) -> tuple[tuple[float, float], ...]:
    pts: list[tuple[float, float]] = []
    world.body.each_arbiter(lambda arb: pts.extend((p.point_a.x, p.point_a.y) for p in arb.contact_point_set.points))
    return tuple(pts)


def world_frame(world: World, sensing, decision: Decision | None, duty: tuple[float, float]) -> Frame:
    """What a frame draws of ``world``'s robot this tick (its sensing, decision and duty)."""
    return Frame(
        tick=world.steps, time_s=world.time_s, pose=world.pose, mm=(sensing.mm_left, sensing.mm_right),
        bearing=sensing.bearing, state=None if decision is None else decision.state,
        action=None if decision is None else decision.action, duty=(float(duty[0]), float(duty[1])),
        flags=sensing.flags & FLAG_CONTACT, contacts=world.collisions,  # telemetry's bits; bit 1 is the memory's
        contact_points=_contact_points(world) if sensing.contact else (),
        movers=tuple((x, y, r) for x, y, _, _, r in world.movers), reached=bool(world.reached),
    )


class Recorder(Controller):
    """Drives with the controller it is put :meth:`around` and keeps a :class:`Frame` per tick;
    ``decision(inner)`` is the tick's decision (``inner.last`` for the Q-BV; for a HIL
    controller, the board's)."""

    def __init__(self, decision: Callable[[Controller], Decision | None] = _last_decision):
        self.decision = decision
        self.frames: list[Frame] = []
        self._world: World | None = None

    def around(self, inner: Controller) -> Recorder:
        """Record ``inner``'s episode: returns the recorder, to drive in its place."""
        self.inner = inner
        self.name, self.knows = inner.name, inner.knows
        return self

    def reset(self, world: World) -> None:
        self._world = world
        self.frames = []
        self.inner.reset(world)

    def act(self, world: World, sensing) -> tuple[float, float]:
        out = self.inner.act(world, sensing)
        self.frames.append(world_frame(world, sensing, self.decision(self.inner), out))
        return out

    def memory_bytes(self) -> int:
        return self.inner.memory_bytes()

    def recording(self, title: str) -> Recording:
        """The frames so far plus the world as the episode left it (holding the last decision)."""
        w = self._world
        if w is None:
            raise BvqError("nothing recorded: the episode never started")
        last = self.frames[-1] if self.frames else None
        end = world_frame(w, w.sense(), None, w.wheel_duty)
        if last is not None:
            end = end._replace(state=last.state, action=last.action)
        return Recording(world_scene(w, title), [*self.frames, end])


def world_scene(world: World, title: str) -> Scene:
    """A world's fixed scene: its layout, goal and robot (``world.reset`` must have run)."""
    lay = world.layout
    return Scene(
        title=title, rays=world.sensor_rays(), body_radius_m=world.robot.radius_m, max_mm=max(world.mm_table),
        action_names=tuple(a.name for a in world.pipeline.actions.actions), pwm_max=world.pipeline.target.pwm_max,
        size=lay.size, rects=lay.rects, goal=world.goal, goal_radius_m=world.robot.goal.radius_mm / 1000.0,
    )


def simulate(controller: Controller, world: World, seed: int, title: str) -> Recording:
    """One seeded episode of ``controller`` in ``world``, recorded tick by tick."""
    rec = Recorder().around(controller)
    run_episode(world, rec, seed)
    return rec.recording(title)


def log_scene(world: World, action_names: tuple[str, ...], pwm_max: int, title: str) -> Scene:
    """A telemetry log has no map: the scene is the robot of ``world``'s config alone, its duty
    counts scaled by the logging board's ``pwm_max``."""
    return Scene(title=title, rays=world.sensor_rays(), body_radius_m=world.robot.radius_m,
                 max_mm=max(world.mm_table), action_names=action_names, pwm_max=pwm_max)


def from_columns(cols: dict[str, list[float]], scene: Scene, where: str = "log") -> Recording:
    """A log's columns as frames; the pose columns, when present, place the robot on its path."""
    n = len(cols["seq"])
    if n == 0:
        raise BvqError(f"{where}: the log has no frames to render")
    posed = all(c in cols for c in POSE_COLUMNS)
    t0, pwm = cols["time_ms"][0], float(scene.pwm_max)
    frames, contacts, was = [], 0, False
    for i in range(n):
        flags = int(cols["flags"][i])
        touch = bool(flags & FLAG_CONTACT)
        contacts += touch and not was
        was = touch
        pose = None
        if posed:
            th = math.remainder(cols["heading"][i] / BAM_PER_RAD, math.tau)
            pose = (cols["x_mm"][i] / 1000.0, cols["y_mm"][i] / 1000.0, th)
        frames.append(Frame(
            tick=int(cols["seq"][i]), time_s=(cols["time_ms"][i] - t0) / 1000.0, pose=pose,
            mm=(int(cols["mm_l"][i]), int(cols["mm_r"][i])), bearing=int(cols["bearing"][i]),
            state=int(cols["state"][i]), action=int(cols["action"][i]),
            duty=(cols["pwm_l"][i] / pwm, cols["pwm_r"][i] / pwm), flags=flags, contacts=contacts,
        ))
    return Recording(scene, frames)


def from_log(path: str | os.PathLike, scene: Scene) -> Recording:
    """A ``bvq monitor --csv`` log, checked by :func:`read_log`."""
    return from_columns(read_log(path), scene, str(path))
