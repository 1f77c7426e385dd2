"""One seeded episode of one controller in one world, and the metrics every report uses."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from bvq.controllers.base import Controller
from bvq.sim.energy import EnergyMeter

LOW_SPEED_MPS = 0.10  #: contacts slower than this count as "low-speed" (paper section 4.4)


@dataclass
class EpisodeResult:
    success: bool
    collisions: int
    path_length_m: float
    time_s: float
    steps: int
    curvature_var: float  #: variance of path curvature, (rad/m)^2, the paper's "rad/m^2"
    impact_speeds: list[float]
    decide_us: float  #: mean host time per controller decision
    trajectory: list[tuple[float, float, float]] = field(default_factory=list)
    energy_j: float = 0.0  #: electrical energy from the pack (bvq.sim.power, docs/energy.md)
    mean_power_w: float = 0.0
    peak_power_w: float = 0.0  #: highest 20 ms-average power
    peak_current_a: float = 0.0  #: highest |armature current| of either motor
    motor_energy_j: float = 0.0  #: the part of energy_j the wheels cost beyond the electronics
    high_load_s: float = 0.0  #: time a motor drew over half its stall current
    odometry_error_m: float = 0.0  #: at the end: the board's estimated position against the true one
    arrived: bool = False  #: the robot stopped, sure it had arrived (a stop outside the zone when not a success)

    @property
    def low_speed_share(self) -> float:
        """Share of contacts under 10 cm/s (1.0 for an episode without contacts)."""
        if not self.impact_speeds:
            return 1.0
        return sum(1 for v in self.impact_speeds if v < LOW_SPEED_MPS) / len(self.impact_speeds)


def curvature_variance(poses: list[tuple[float, float, float]], min_step_m: float = 0.01) -> float:
    """Variance of heading change per metre, sampled every ``min_step_m`` of travel.

    Resampling by distance keeps a robot turning on the spot from dividing by ~0.
    """
    if len(poses) < 2:
        return 0.0
    kappas = []
    x0, y0, th0 = poses[0]
    for x, y, th in poses[1:]:
        ds = math.hypot(x - x0, y - y0)
        if ds >= min_step_m:
            dth = (th - th0 + math.pi) % (2 * math.pi) - math.pi
            kappas.append(dth / ds)
            x0, y0, th0 = x, y, th
    if len(kappas) < 2:
        return 0.0
    m = sum(kappas) / len(kappas)
    return sum((k - m) ** 2 for k in kappas) / (len(kappas) - 1)


def run_episode(world, controller: Controller, seed: int, layout_seed: int | None = None,
                record: bool = False) -> EpisodeResult:
    """Reset ``world`` with the seeds, let ``controller`` drive until it arrives (by the board's
    odometry, or truly: ``cfg.bearing``) or the step cap; a success is an arrival in the goal zone."""
    sensing = world.reset(seed, layout_seed)
    controller.reset(world)
    meter = EnergyMeter.for_world(world)
    meter.start(world)
    update_energy = meter.update
    poses = [world.pose]
    spent = 0
    max_steps = world.max_steps
    clock = time.perf_counter_ns
    while world.steps < max_steps and not world.reached:
        t0 = clock()
        left, right = controller.act(world, sensing)
        spent += clock() - t0
        world.step(left, right)
        update_energy(world)
        sensing = world.sense()
        poses.append(world.pose)
    return EpisodeResult(
        success=bool(world.success),
        collisions=int(world.collisions),
        path_length_m=float(world.path_length),
        time_s=float(world.time_s),
        steps=int(world.steps),
        curvature_var=curvature_variance(poses),
        impact_speeds=list(world.impact_speeds),
        decide_us=spent / 1000.0 / max(1, world.steps),
        trajectory=poses if record else [],
        energy_j=meter.energy_j,
        mean_power_w=meter.mean_power_w,
        peak_power_w=meter.peak_power_w,
        peak_current_a=meter.peak_current_a,
        motor_energy_j=meter.motor_energy_j,
        high_load_s=meter.high_load_s,
        odometry_error_m=float(world.odometry_error_m),
        arrived=bool(world.reached),
    )
