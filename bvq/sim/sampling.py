"""One robot's two Sharp sensors as the simulator reads them: each ray cast into the episode's
space, the nearest hit's distance with the sensor's noise, the datasheet's curve, this unit's
slope and level (``cfg.reality``), and the board's ADC. It runs whenever a sensor's
sample-and-hold is due, so it keeps to plain floats and pymunk's C query (:mod:`bvq.sim.chipmunk`).
"""

from __future__ import annotations

import math
from typing import Callable

from bvq.pipeline import sharp
from bvq.pipeline.targets import Target
from bvq.robot import RobotProfile
from bvq.sim.chipmunk import ffi, lib
from bvq.sim.config import SimConfig
from bvq.sim.realities import true_sensors
from bvq.sim.sensors import sensor_rays


class SharpSampler:
    """The two sensors of one :class:`~bvq.sim.world.World`; :meth:`bind` gives it each episode's space."""

    def __init__(self, cfg: SimConfig, robot: RobotProfile, target: Target, fast: bool):
        s, real = cfg.sensor, cfg.reality
        self.fast = fast  #: query through pymunk's C function (:data:`bvq.sim.chipmunk.HAVE_CFFI`)
        self.sigma = s.noise_pct / 100.0
        self.range = s.max_range_m
        self.adc_pow, self.adc_vref, self.adc_max = 1 << target.adc_bits, target.vref_mv, target.adc_max
        self.v_none = sharp.V_FLOOR
        self.vshift = (real.sharp_shift_left_v, real.sharp_shift_right_v)
        self.vgain = (real.sharp_gain_left, real.sharp_gain_right)
        #: (left rays, right rays) where the simulated body's sensors truly look (a mount error turns them)
        self.rays = sensor_rays(true_sensors(robot, real), self.range)

    def bind(self, space, ray_filter) -> None:
        """The episode's space, and what the rays may hit in it."""
        self.space, self.ray_filter = space, ray_filter
        if self.fast:
            self.cp_space, self.qinfo = space._space, ffi.new("cpSegmentQueryInfo *")

    def sample(self, side: int, x: float, y: float, th: float, normal: Callable[[], float]) -> tuple[int, float]:
        """One fresh reading of a sensor of the robot at (x, y, th): (ADC code, true distance in m
        of its nearest ray); ``normal`` draws the noise (the world's generator)."""
        c, s = math.cos(th), math.sin(th)
        true_d = -1.0
        for ox, oy, dx, dy, back, L in self.rays[side]:
            ax = x + c * ox - s * oy
            ay = y + s * ox + c * oy
            bx = ax + (c * dx - s * dy) * L
            by = ay + (s * dx + c * dy) * L
            if self.fast:
                info = self.qinfo
                hit = lib.cpSpaceSegmentQueryFirst(self.cp_space, (ax, ay), (bx, by), 0.0, self.ray_filter, info)
                alpha = -1.0 if hit == ffi.NULL else info.alpha
            else:
                hit = self.space.segment_query_first((ax, ay), (bx, by), 0.0, self.ray_filter)
                alpha = -1.0 if hit is None else hit.alpha
            if alpha >= 0.0:
                d = alpha * L - back
                d = 0.0 if d < 0.0 else d
                if true_d < 0.0 or d < true_d:
                    true_d = d
        if true_d < 0.0:
            volts = self.v_none
            true_d = self.range
        else:
            d = true_d
            if self.sigma:
                d *= 1.0 + self.sigma * normal()
                if d < 0.0:
                    d = 0.0
            volts = sharp.voltage(d * 100.0)
        volts = volts * self.vgain[side] + self.vshift[side]  # this unit's slope and level (1.0, 0.0: exact)
        # Target.adc_code, inlined with the same float operations in the same order
        code = int(volts * 1000.0 * self.adc_pow / self.adc_vref)
        return (0 if code < 0 else self.adc_max if code > self.adc_max else code), true_d
