"""A controller driven through the calibrations a board learned (the wheel trim and the Sharp
floors, ``training.online`` of a learned policy): the floors correct the ADC codes its distances
come from, and the trim scales its duties.

Why: the online study's learner wins back the perturbed robots' losses with these two, which
are about the robot, not the table; any controller could use them. This wraps the classical BV,
so that the study can say how much of the win is the calibration's.
"""

from __future__ import annotations

from bvq.controllers.base import Controller
from bvq.pipeline import sensor_floor as sf
from bvq.pipeline.trim import ONE, learned_t


class Calibrated(Controller):
    def __init__(self, inner: Controller, online: dict):
        self.inner = inner
        self.name = f"{inner.name} + learned calibration"
        self.knows = inner.knows
        self.t = learned_t(online)
        self.floor = sf.learned(online)

    def reset(self, world) -> None:
        self.inner.reset(world)

    def act(self, world, sensing) -> tuple[float, float]:
        if self.floor is not None:
            fp, fl = self.floor
            sensing = sensing._replace(mm_left=world.mm_table[fl.fix(fp, 0, sensing.adc_left)],
                                       mm_right=world.mm_table_right[fl.fix(fp, 1, sensing.adc_right)])
        left, right = self.inner.act(world, sensing)
        t = self.t  # the trim's scale, in floats as the classical BV's duties are
        return left * (ONE - max(t, 0)) / ONE, right * (ONE + min(t, 0)) / ONE

    def memory_bytes(self) -> int:
        return self.inner.memory_bytes() + 2 + (4 if self.floor else 0)
