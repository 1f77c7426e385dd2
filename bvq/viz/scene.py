"""What a watchable episode holds, whatever its source: the fixed scene and one record per tick."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

Ray = tuple[tuple[float, float], tuple[float, float]]  #: body-frame (sensor face, unit look direction)


@dataclass(frozen=True)
class Scene:
    """What stays put for a whole episode. ``size`` is None when there is no map (a telemetry
    log): the robot is then drawn on its own (or along its logged path)."""

    title: str
    rays: tuple[Ray, ...]  #: one beam per ray, the left sensor's rays first, then the right's
    body_radius_m: float
    max_mm: int  #: the farthest distance the sensors report: the top of the beams' colour scale
    action_names: tuple[str, ...]
    pwm_max: int  #: duty counts at full scale (telemetry logs duty in counts)
    size: tuple[float, float] | None = None  #: arena inside its walls, m
    rects: tuple[tuple[float, float, float, float], ...] = ()
    goal: tuple[float, float] | None = None
    goal_radius_m: float = 0.0


class Frame(NamedTuple):
    """One tick: what the robot sensed, what it decided, where it was."""

    tick: int
    time_s: float
    pose: tuple[float, float, float] | None  #: (x, y, theta) in m and rad; None: not known
    mm: tuple[int, int]  #: left, right distance after the LUT (what the controller believes)
    bearing: int  #: goal direction relative to the heading, uint16 binary angle
    state: int | None  #: None: the controller has no discrete state
    action: int | None
    duty: tuple[float, float]  #: wheel PWM fractions, -1..1
    flags: int  #: telemetry flag bits (bit 0 contact)
    contacts: int  #: contact events so far
    contact_points: tuple[tuple[float, float], ...] = ()
    movers: tuple[tuple[float, float, float], ...] = ()  #: (x, y, radius)
    reached: bool = False


@dataclass(frozen=True)
class Recording:
    scene: Scene
    frames: list[Frame]
