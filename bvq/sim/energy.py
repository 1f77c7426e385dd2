"""Energy per episode: integrates :class:`bvq.sim.power.PowerModel` over the 50 Hz ticks.

After each ``world.step`` the meter reads the PWM fractions the tick was driven with
(``world.wheel_duty``, clamped) and each wheel's *actual* angular speed (``world.wheel_omega``,
rad/s, from the chassis motion after the tick's contacts, rolling without slip). A robot
pushing a wall therefore has its wheels near 0 rad/s and draws near stall current, although
the world's velocity-controlled drive keeps its commanded wheel speed. Each tick is
integrated at the midpoint of the wheel speeds at its start and end, with the tick's duty.

Part of the simulator because the trainer (energy cost) and the episode runner both meter ticks.
"""

from __future__ import annotations

from functools import lru_cache

from bvq.sim.power import PowerModel


def model_for_robot(robot) -> PowerModel:
    """The default parts, calibrated to a robot profile's top speed, wheel and mass; cached."""
    d = robot.drive
    return _calibrated(d.max_speed_mps, d.wheel_radius_mm / 1000.0, robot.body.mass_kg)


@lru_cache(maxsize=32)
def _calibrated(max_speed_mps: float, wheel_radius_m: float, mass_kg: float) -> PowerModel:
    return PowerModel.calibrated(max_speed_mps, wheel_radius_m, mass_kg)


class EnergyMeter:
    """Accumulates one episode's electrical energy. ``start(world)`` after reset, then
    ``update(world)`` after every step (or :meth:`add` with explicit numbers)."""

    __slots__ = ("model", "energy_j", "time_s", "peak_power_w", "peak_current_a", "high_load_s",
                 "high_current_a", "last_step_j", "_om_l", "_om_r")

    #: a motor above this share of its full-duty stall current counts as "high load"
    HIGH_LOAD_SHARE = 0.5

    def __init__(self, model: PowerModel) -> None:
        self.model = model
        self.high_current_a = self.HIGH_LOAD_SHARE * model.stall_current(1.0)
        self.reset()

    @classmethod
    def for_world(cls, world) -> "EnergyMeter":
        """A meter whose motors are calibrated to the world's robot (top speed, wheel, mass)."""
        return cls(model_for_robot(world.robot))

    def reset(self, omega_l: float = 0.0, omega_r: float = 0.0) -> None:
        self.energy_j = 0.0
        self.time_s = 0.0
        self.peak_power_w = 0.0
        self.peak_current_a = 0.0
        self.high_load_s = 0.0
        self.last_step_j = 0.0
        self._om_l = omega_l
        self._om_r = omega_r

    def start(self, world) -> None:
        """Zero the meter and take the wheel speeds the first tick starts from."""
        om_l, om_r = world.wheel_omega
        self.reset(om_l, om_r)

    def add(self, duty_l: float, duty_r: float, omega_l: float, omega_r: float, dt: float) -> float:
        """One tick of ``dt`` seconds ending with wheel speeds ``omega_*``; returns its joules."""
        p, i = self.model.power(duty_l, duty_r, 0.5 * (self._om_l + omega_l), 0.5 * (self._om_r + omega_r))
        self._om_l, self._om_r = omega_l, omega_r
        e = p * dt
        self.energy_j += e
        self.time_s += dt
        self.last_step_j = e
        if p > self.peak_power_w:
            self.peak_power_w = p
        if i > self.peak_current_a:
            self.peak_current_a = i
        if i > self.high_current_a:
            self.high_load_s += dt
        return e

    def update(self, world) -> float:
        """Integrate the tick ``world.step`` just ran; returns its joules."""
        dl, dr = world.wheel_duty
        om_l, om_r = world.wheel_omega
        return self.add(dl, dr, om_l, om_r, world.cfg.dt_s)

    @property
    def motor_energy_j(self) -> float:
        """What the wheels cost beyond the constant electronics draw."""
        return self.energy_j - self.model.p_const_w * self.time_s

    @property
    def mean_power_w(self) -> float:
        return self.energy_j / self.time_s if self.time_s > 0.0 else 0.0
