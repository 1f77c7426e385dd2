"""A watchable arena episode: every robot's frame on every tick (:mod:`bvq.viz.arena_render`
draws it). The recorder is the episode loop's observer (:func:`bvq.controllers.arena_episode.
run_arena_episode`), so it sees each robot's sensing, decision and duty just before the physics."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

from bvq.controllers.arena_episode import run_arena_episode
from bvq.controllers.base import Controller
from bvq.errors import BvqError
from bvq.pipeline.reference import Decision
from bvq.viz.scene import Frame, Scene
from bvq.viz.sources import world_frame, world_scene


@dataclass(frozen=True)
class ArenaRecording:
    title: str
    scenes: tuple[Scene, ...]  #: one per robot (its rays, body, goal); the map is the first one's
    frames: list[tuple[Frame, ...]]  #: per tick, one frame per robot


def _last(controller) -> Decision | None:
    return getattr(controller, "last", None)


class ArenaRecorder:
    """Keeps every robot's :class:`Frame` each tick; ``decision(controller)`` is a robot's
    decision this tick (``last`` for the Q-BV; a HIL controller's board's)."""

    def __init__(self, controllers: Sequence[Controller],
                 decision: Callable[[Controller], Decision | None] = _last):
        self.controllers, self.decision = list(controllers), decision
        self.frames: list[tuple[Frame, ...]] = []
        self._arena = None

    def observe(self, arena, sensings, duties, out) -> None:
        self._arena = arena
        self.frames.append(tuple(world_frame(w, s, self.decision(c) if o else None, d)
                                 for w, s, c, d, o in zip(arena.worlds, sensings, self.controllers, duties, out)))

    def recording(self, title: str) -> ArenaRecording:
        """The frames so far and the arena as the episode left it (each robot's last decision held)."""
        a = self._arena
        if a is None:
            raise BvqError("nothing recorded: the episode never started")
        last = self.frames[-1]
        end = tuple(world_frame(w, s, None, w.wheel_duty)._replace(state=f.state, action=f.action)
                    for w, s, f in zip(a.worlds, a.sense(), last))
        return ArenaRecording(title, tuple(world_scene(w, f"robot {k}") for k, w in enumerate(a.worlds)),
                              [*self.frames, end])


def simulate_arena(controllers: Sequence[Controller], arena, seed: int, title: str) -> ArenaRecording:
    """One seeded arena episode, every robot recorded tick by tick."""
    rec = ArenaRecorder(controllers)
    run_arena_episode(arena, controllers, seed, observe=rec.observe)
    return rec.recording(title)
