"""What the board computes about where it is, in the simulator: wheel-encoder counts from the
simulated wheels, then the pipeline's fixed-point odometry (the firmware's twin), its bearing
to the goal and its belief that it has arrived.

**Encoders.** A wheel's counter is ``floor(revolutions * counts_per_rev)`` as a uint16, the
revolutions integrated from the motor model's rim speed over the *true* circumference
(``1 + reality.wheel_scale_*`` times the profile's). The rim speed is the motor's, not the
chassis's: when the drive pushes into an obstacle the wheels keep turning and slip on the floor,
so the counts run on while the robot stands still, as on a real robot. A single-channel encoder
counts each edge up or down as the firmware does, by the board's estimate of which way the wheel
turns (:mod:`bvq.pipeline.wheel_dir`, from the PWM driven): the true rotation only where the
estimate has it right. Without encoders the board integrates the duties it drove instead (open
loop).

**Goal.** The layout's goal, expressed in the start pose's frame (x ahead, y left), rounded to
whole mm: what a user measuring from where they put the robot would give it.
"""

from __future__ import annotations

import math

from bvq.pipeline.actions import round_half_away
from bvq.pipeline.odometry import Odometry
from bvq.pipeline.tick import Memory, memory_count, memory_flag
from bvq.pipeline.wheel_dir import WheelDir
from bvq.robot.profile import odo_params


class BoardEstimate:
    """The encoder counters, the odometry and the memory stage of one simulated robot."""

    def __init__(self, robot, reality, pipeline):
        pwm_max = pipeline.target.pwm_max
        self.odo = Odometry(odo_params(robot, pwm_max))
        self.pipeline = pipeline
        self.memory = Memory()
        self.pwm_max = pwm_max
        self.encoders = robot.has_encoders
        k = self.odo.p.wheel_k
        self.wheel = WheelDir(k) if k else None  #: a single channel's direction, as the board's
        wheel = 2.0 * math.pi * robot.drive.wheel_radius_mm / 1000.0
        cpr = robot.encoders.counts_per_rev if self.encoders else 0.0
        #: counts per metre of rim travel, each wheel's own (its true circumference)
        self._per_m = (cpr / (wheel * (1.0 + reality.wheel_scale_left)),
                       cpr / (wheel * (1.0 + reality.wheel_scale_right)))

    def reset(self, start: tuple[float, float, float], goal: tuple[float, float]) -> None:
        sx, sy, th = start
        gx, gy = goal[0] - sx, goal[1] - sy
        c, s = math.cos(th), math.sin(th)
        self.odo.reset(0, 0)
        self.odo.set_goal(round_half_away((c * gx + s * gy) * 1000.0), round_half_away((-s * gx + c * gy) * 1000.0))
        self._m_l = self._m_r = 0.0  # rim travel so far, m
        self._e_l = self._e_r = 0  # channel A's edges so far, signed by the true rotation
        if self.wheel is not None:
            self.wheel.reset()
        self.count_l = self.count_r = 0
        self.memory = Memory()
        self.odo.look()  # tick 0, as the board's first bvq_sense sees it

    def remember(self, mm_l: int, mm_r: int) -> None:
        """The memory stage's counters, from the LUT distances this tick decides on."""
        memory_count(self.pipeline, self.memory, mm_l, mm_r)

    def blocked(self, bearing: int) -> int:
        """The memory stage's flag for the bearing this tick decides on."""
        return memory_flag(self.pipeline, self.memory, bearing)

    def tick(self, v_l: float, v_r: float, duty_l: float, duty_r: float, dt: float, held: bool = False) -> None:
        """After a physics tick: the counters move, then the board's odometry steps (at the
        next tick's start, from the motion since: the counts, or the duties it just drove);
        ``held``: the body touched something in that tick (the bumper's flag the board reads)."""
        m_l = self._m_l = self._m_l + v_l * dt
        m_r = self._m_r = self._m_r + v_r * dt
        if self.encoders:
            per_l, per_r = self._per_m
            if self.wheel is None:
                self.count_l = math.floor(m_l * per_l) & 0xFFFF
                self.count_r = math.floor(m_r * per_r) & 0xFFFF
            else:
                self._count_single(math.floor(m_l * per_l), math.floor(m_r * per_r), duty_l, duty_r)
            self.odo.step(self.count_l, self.count_r, held)
        else:
            self.odo.step(round_half_away(duty_l * self.pwm_max), round_half_away(duty_r * self.pwm_max), held)
        self.odo.look()

    def _count_single(self, e_l: int, e_r: int, duty_l: float, duty_r: float) -> None:
        """A single channel's counters: this tick's edges (the rim's, signed by its true
        rotation) counted by the direction the duties just driven give the board's estimate."""
        pwm = self.pwm_max
        dir_l, dir_r = self.wheel.drive(round_half_away(duty_l * pwm), round_half_away(duty_r * pwm))
        self.count_l = (self.count_l + dir_l * abs(e_l - self._e_l)) & 0xFFFF
        self.count_r = (self.count_r + dir_r * abs(e_r - self._e_r)) & 0xFFFF
        self._e_l, self._e_r = e_l, e_r
