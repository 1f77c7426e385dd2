"""The odometry calibration's runs in the simulator: the robot drives a square clockwise and
counter-clockwise (UMBmark, Borenstein & Feng 1996) and a straight line, steered by the board's
own odometry, in an empty arena; each run's log is what a board's telemetry gives (the encoder
counters every tick) and where the robot truly stopped, which a user would measure.

The driver is scripted, not the firmware's controller: it turns in place to the next corner
by the board's heading, drives to it with a gentle duty (no wheel slip on the default floor)
and slows down as the corner nears. How precisely it stops does not matter to the fit
(:mod:`bvq.robot.umbmark` integrates the logged counts, whatever path they drove).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from bvq.errors import BvqError
from bvq.robot import umbmark
from bvq.robot.umbmark import Measured, increments
from bvq.sim.config import SimConfig
from bvq.sim.world import World

TURN_UNITS = 2**32  #: the board's heading units per revolution
#: the driver's duties: at most this on a leg, this much per radian of heading error, the least that moves
CRUISE, STEER, CREEP = 0.45, 1.2, 0.06
TURN_MAX = 0.3
#: a turn is done within this many radians, a leg within this many mm of its corner (along the leg)
TURN_TOL, LEG_TOL_MM = 0.004, 1.5
#: ticks standing still after a run (the motors' lag runs out), and the most a leg may take
SETTLE_TICKS, LEG_TICKS = 40, 3000
MARGIN_M = 1.0  #: room between the runs' path and the arena's walls


@dataclass(frozen=True)
class Run:
    """One run's log: its kind, the encoder counters after every tick (the first entry: at the
    start), where the robot truly stopped in the start pose's frame (mm; x ahead, y left)."""

    kind: str  #: "ccw", "cw" or "straight"
    counts: tuple[tuple[int, int], ...]
    true_end_mm: tuple[float, float]
    board_end_mm: tuple[float, float]  #: where the board believes it stopped


def corners(kind: str, side_mm: float) -> list[tuple[float, float]]:
    """The corners a run drives to, in the start pose's frame."""
    if kind == "straight":
        return [(side_mm, 0.0)]
    s = 1.0 if kind == "ccw" else -1.0
    return [(side_mm, 0.0), (side_mm, s * side_mm), (0.0, s * side_mm), (0.0, 0.0)]


def arena_config(cfg: SimConfig, side_mm: float) -> SimConfig:
    """``cfg``'s world emptied and sized for both squares side by side, no start jitter."""
    arena = side_mm / 1000.0 * 2 + 2 * MARGIN_M
    return replace(cfg, maze=replace(cfg.maze, density=0.0, arena_m=arena), start_pos_noise_m=0.0,
                   start_heading_noise_rad=0.0)


class _Driver:
    """Drives one run on the board's estimate and logs the counters."""

    def __init__(self, world: World):
        self.w = world
        self.log: list[tuple[int, int]] = [(world.board.count_l, world.board.count_r)]

    def pose(self) -> tuple[float, float, float]:
        o = self.w.board.odo
        return o.x / 256.0, o.y / 256.0, o.th * 2 * math.pi / TURN_UNITS

    def step(self, left: float, right: float) -> None:
        self.w.step(left, right)
        self.log.append((self.w.board.count_l, self.w.board.count_r))

    def settle(self) -> None:
        for _ in range(SETTLE_TICKS):
            self.step(0.0, 0.0)

    def turn_to(self, heading: float) -> None:
        for _ in range(LEG_TICKS):
            err = math.remainder(heading - self.pose()[2], 2 * math.pi)
            if abs(err) < TURN_TOL:
                break
            u = max(CREEP, min(TURN_MAX, abs(err) * STEER)) * math.copysign(1.0, err)
            self.step(-u, u)
        self.settle()

    def leg(self, start: tuple[float, float], end: tuple[float, float]) -> None:
        ux, uy = end[0] - start[0], end[1] - start[1]
        n = math.hypot(ux, uy)
        ux, uy = ux / n, uy / n
        for _ in range(LEG_TICKS):
            x, y, th = self.pose()
            left = (end[0] - x) * ux + (end[1] - y) * uy
            if left <= LEG_TOL_MM:
                break
            err = math.remainder(math.atan2(end[1] - y, end[0] - x) - th, 2 * math.pi) if left > 80 else 0.0
            v = max(CREEP, min(CRUISE, left / 400.0))
            w = max(-0.5 * v, min(0.5 * v, STEER * err))
            self.step(v - w, v + w)
        self.settle()


def drive(cfg: SimConfig, robot, kind: str, side_mm: float, seed: int = 0) -> Run:
    """One run of ``kind`` with legs of ``side_mm`` in the empty arena of :func:`arena_config`:
    the square's start is ``MARGIN_M`` from the walls, on the side its turns keep inside."""
    world = World(arena_config(cfg, side_mm), robot=robot)
    world.reset(seed)
    a = world.layout.size[1]
    x0, y0 = MARGIN_M, (MARGIN_M if kind != "cw" else a - MARGIN_M)
    world.place(x0, y0, 0.0)
    world.board.reset((x0, y0, 0.0), world.goal)
    d = _Driver(world)
    here = (0.0, 0.0)
    for corner in corners(kind, side_mm):
        x, y, _ = d.pose()
        d.turn_to(math.atan2(corner[1] - y, corner[0] - x))
        d.leg(here, corner)
        here = corner
    tx, ty, _ = world.pose
    bx, by, _ = d.pose()
    return Run(kind, tuple(d.log), ((tx - x0) * 1000.0, (ty - y0) * 1000.0), (bx, by))


@dataclass(frozen=True)
class Plan:
    """How a calibration drives and measures (``bvq calibrate --odometry``'s options)."""

    side_mm: float = 2000.0  #: the square's side, and the straight run's length
    each: int = 5  #: squares each way (UMBmark's 5)
    straight: int = 2  #: straight runs
    error_mm: float = 5.0  #: the measurements' error: uniform within +- this, per axis


def measured(run: Run, open_loop: bool, error_mm: float, rng) -> Measured:
    """``run`` as the fit takes it, its end measured to within +-``error_mm`` (uniform, per axis)."""
    dl, dr = increments(run.counts, open_loop)
    ex, ey = rng.uniform(-error_mm, error_mm, 2) if error_mm else (0.0, 0.0)
    return Measured(run.kind, dl, dr, (run.true_end_mm[0] + float(ex), run.true_end_mm[1] + float(ey)))


def simulated_runs(cfg: SimConfig, robot, plan: Plan, seed: int = 0) -> list[Measured]:
    """``plan.each`` squares each way and ``plan.straight`` straight runs driven by ``robot``'s
    odometry in the simulated robot of ``cfg`` (its ``[reality]`` is the truth), their ends
    measured to ``plan.error_mm`` (seeded)."""
    if not robot.has_encoders:
        raise BvqError("odometry calibration in the simulator: the robot has no encoders (the simulated "
                       "duties are not logged as counts)")
    rng = np.random.default_rng(seed)
    kinds = ["ccw", "cw"] * plan.each + ["straight"] * plan.straight
    runs = [drive(cfg, robot, k, plan.side_mm, seed * 1000 + i) for i, k in enumerate(kinds)]
    return [measured(r, False, plan.error_mm, rng) for r in runs]


def calibrate(cfg: SimConfig, robot, plan: Plan, seed: int = 0):
    """The whole calibration against the simulated robot of ``cfg``: (the fit, the calibrated profile)."""
    pwm_max = World(cfg, robot=robot).pipeline.target.pwm_max
    got = umbmark.fit(simulated_runs(cfg, robot, plan, seed), umbmark.believed(robot, pwm_max))
    return got, umbmark.calibrated(robot, got.wheels, pwm_max)
