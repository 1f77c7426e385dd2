"""The envelope: the robots users build, as ranges of the profile's fields.

A controller is judged on profiles spread over these ranges (``experiments/robots/*.toml``:
the envelope's corners and a seeded sample of its inside, :func:`design`), and ``bvq robot
check`` says where a user's profile sits (:func:`outside`). The ranges come from the robots
people build with two Sharp GP2Y0A21 (docs/robot.md, "The envelope"), not from what any
controller handles well: they were fixed before any tuning.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from bvq.boards import get_board
from bvq.robot.profile import (Body, Board, Drive, Encoders, RobotProfile, Sensor, Sensors,
                               validate)


@dataclass(frozen=True)
class Range:
    """One field's span in the envelope; ``get`` reads it from a profile."""

    key: str
    lo: float
    hi: float
    unit: str
    why: str

    def get(self, p: RobotProfile) -> float:
        obj = p
        for part in self.key.split("."):
            obj = getattr(obj, part)
        return abs(obj) if self.key.startswith("sensors.") else obj


RANGES = (
    Range("sensors.left.mount_deg", 10, 50, "deg", "where a pair sits on the rim, either side of the nose"),
    Range("sensors.right.mount_deg", 10, 50, "deg", "the same on the right (as a magnitude)"),
    Range("sensors.left.look_deg", 0, 50, "deg", "where a beam points: straight ahead to well out"),
    Range("sensors.right.look_deg", 0, 50, "deg", "the same on the right (as a magnitude)"),
    Range("body.radius_mm", 60, 120, "mm", "from a 12 cm 2WD kit to a 24 cm round base"),
    Range("drive.wheel_radius_mm", 20, 60, "mm", "N20 micro-gearmotor wheels to 12 cm wheels"),
    Range("drive.max_speed_mps", 0.15, 0.5, "m/s", "a slow geared base to a fast small chassis"),
)
#: the wheelbase spans half the body's width to all of it (checked by :func:`outside`)
WHEELBASE_FRAC = (0.5, 1.0)
BOARDS = ("arduino-mega", "arduino-uno", "arduino-nano", "stm32f103")
ENCODERS = ("quadrature", "single", "none")
BEAMS = ("ray", "cone")


def outside(p: RobotProfile) -> list[str]:
    """One line per field of ``p`` outside the envelope (empty: inside)."""
    out = []
    for r in RANGES:
        v = r.get(p)
        if not r.lo <= v <= r.hi:
            out.append(f"{r.key} = {v:g} {r.unit} is outside the envelope's {r.lo:g}-{r.hi:g} {r.unit} ({r.why})")
    width = 2 * p.body.radius_mm
    lo, hi = (f * width for f in WHEELBASE_FRAC)
    if not lo <= p.drive.wheelbase_mm <= hi:
        out.append(f"drive.wheelbase_mm = {p.drive.wheelbase_mm:g} mm is outside the envelope's {lo:g}-{hi:g} mm "
                   "(half to all of the body's width)")
    return out


def make(name: str, *, mount: float, look: float, beam: str, radius: float, wheelbase: float,
         wheel: float, speed: float, encoders: str, board: str) -> RobotProfile:
    """A symmetric robot of the envelope; its mass grows with its footprint (0.5 kg at 90 mm)."""
    mass = round(0.5 * (radius / 90.0) ** 2, 2)
    return validate(RobotProfile(
        name=name,
        body=Body(radius_mm=radius, mass_kg=mass),
        drive=Drive(wheelbase_mm=wheelbase, wheel_radius_mm=wheel, max_speed_mps=speed),
        sensors=Sensors(beam=beam, left=Sensor(mount, look, 0.0), right=Sensor(-mount, -look, 0.0)),
        encoders=Encoders(kind=encoders),
        board=Board(name=board),
    ))


#: the corners: each extreme of size, speed and sensor spread met by another's opposite
CORNERS = (
    ("corner-small-fast-wide", dict(mount=50, look=50, beam="ray", radius=60, wheelbase=120, wheel=20,
                                    speed=0.5, encoders="quadrature", board="arduino-nano")),
    ("corner-small-slow-narrow", dict(mount=10, look=0, beam="cone", radius=60, wheelbase=60, wheel=20,
                                      speed=0.15, encoders="none", board="arduino-uno")),
    ("corner-large-fast-narrow", dict(mount=10, look=10, beam="ray", radius=120, wheelbase=240, wheel=60,
                                      speed=0.5, encoders="single", board="arduino-mega")),
    ("corner-large-slow-wide", dict(mount=50, look=50, beam="cone", radius=120, wheelbase=120, wheel=60,
                                    speed=0.15, encoders="quadrature", board="arduino-mega")),
    ("corner-small-front-corners", dict(mount=50, look=0, beam="ray", radius=60, wheelbase=120, wheel=60,
                                        speed=0.5, encoders="none", board="arduino-uno")),
    ("corner-large-nose-looking-out", dict(mount=10, look=50, beam="ray", radius=120, wheelbase=240, wheel=20,
                                           speed=0.15, encoders="single", board="arduino-nano")),
)
#: the seed of the inside sample (fixed before any tuning)
SAMPLE_SEED = 2026


def sample(n: int, seed: int = SAMPLE_SEED) -> list[RobotProfile]:
    """``n`` robots drawn uniformly from inside the envelope (rounded to what a user measures)."""
    rng = random.Random(seed)
    out = []
    for i in range(n):
        radius = rng.randint(60, 120)
        kind = rng.choice(ENCODERS)
        boards = [b for b in BOARDS if kind in get_board(b).encoder_kinds]
        out.append(make(
            f"inside-{i + 1:02d}", mount=rng.randint(10, 50), look=rng.randint(0, 50), beam=rng.choice(BEAMS),
            radius=radius, wheelbase=rng.randint(radius, 2 * radius), wheel=rng.randint(20, 60),
            speed=round(rng.uniform(0.15, 0.5), 2), encoders=kind, board=rng.choice(boards)))
    return out


def design(inside: int = 8) -> list[RobotProfile]:
    """The envelope's profiles: the corners, then ``inside`` seeded robots from within."""
    return [make(name, **kw) for name, kw in CORNERS] + sample(inside)


def nearest(p: RobotProfile, profiles: list[RobotProfile]) -> RobotProfile:
    """The profile nearest ``p``, each field scaled by its envelope range (beam and encoders
    count as a full range when they differ)."""
    def dist(q: RobotProfile) -> float:
        d = sum(((r.get(p) - r.get(q)) / (r.hi - r.lo)) ** 2 for r in RANGES)
        d += ((p.drive.wheelbase_mm / p.body.radius_mm - q.drive.wheelbase_mm / q.body.radius_mm) / 1.0) ** 2
        d += float(p.sensors.beam != q.sensors.beam) + float(p.encoders.kind != q.encoders.kind)
        return d

    return min(profiles, key=dist)
