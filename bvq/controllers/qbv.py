"""The Q-learning BV: decides through the integer pipeline reference, exactly as the firmware.

Every tick it calls :func:`bvq.pipeline.reference.decide` on the raw ADC counts, the uint16 goal
bearing and the flags, and the board's decision period (:func:`bvq.pipeline.tick.hold`) keeps
the action chosen every ``pipeline.decision_ticks`` ticks, its duty following each tick's
distances through the reflex. The table is either the float Q-table of the policy file or its
int8 quantization (what the robot stores). A table the board learned on a robot with encoders
comes with the wheel trim it learned beside it (``training.online.trim``, :mod:`bvq.pipeline.trim`):
its duties are scaled by it, as the board drives them with learning paused; one that learned
its Sharp floors too (``training.online.floor``, :mod:`bvq.pipeline.sensor_floor`) reads every
code through them, and keeps its own memory stage on the corrected codes.
"""

from __future__ import annotations

from typing import Sequence

from bvq.boards import DEFAULT_BOARD, target_of
from bvq.controllers.base import Controller
from bvq.pipeline import reference
from bvq.pipeline.policy import Policy
from bvq.pipeline.quantize import quantize
from bvq.pipeline.spec import Pipeline
from bvq.pipeline import sensor_floor as sf
from bvq.pipeline.tick import Hold, Memory, hold, memory_update
from bvq.pipeline.trim import Trim, learned_t
from bvq.robot.curve import unit_pipeline


class QBV(Controller):
    knows = "two IR ranges + goal bearing"

    def __init__(self, pipeline: Pipeline, q: Sequence[Sequence[float]], quantized: bool = False,
                 name: str = "Q-BV", online: dict | None = None):
        self.pipeline = pipeline
        online = online or {}  #: a learned policy's training.online: its trim and floors, if any
        t = learned_t(online)
        self.trim = Trim(t=t) if t else None
        self.floor = sf.learned(online)  #: (params, estimates), or None
        self._memory = Memory()
        self.quantized = quantized
        self.q = [list(r) for r in (quantize(q).q8 if quantized else q)]
        self.name = name + (" (int8)" if quantized else "")
        if pipeline.encoder.reads_contact:
            self.knows = "two IR ranges + goal bearing + contact flag"
        self._pwm = float(pipeline.target.pwm_max)
        self._held = Hold()
        self.last: reference.Decision | None = None

    @classmethod
    def from_policy(cls, policy: Policy, quantized: bool = False, target: str = DEFAULT_BOARD, robot=None) -> QBV:
        """``robot``: read each Sharp through its profile curve's LUT, as the firmware exported for
        that profile does (:func:`bvq.robot.curve.unit_pipeline`; no curves: the typical LUT)."""
        p = policy.pipeline(target_of(target))
        return cls(unit_pipeline(p, robot) if robot is not None else p, policy.q, quantized,
                   online=policy.training.get("online"))

    def reset(self, world) -> None:
        self._held = Hold()
        self._memory = Memory()
        self.last = None

    def act(self, world, sensing) -> tuple[float, float]:
        p = self.pipeline
        adc_l, adc_r, flags = sensing.adc_left, sensing.adc_right, sensing.flags
        if self.floor is not None:
            fp, fl = self.floor
            adc_l, adc_r = fl.fix(fp, 0, adc_l), fl.fix(fp, 1, adc_r)
            blocked = memory_update(p, self._memory, adc_l, adc_r, sensing.bearing)
            flags = (flags & ~reference.FLAG_BLOCKED) | blocked
        d = reference.decide(p, self.q, adc_l, adc_r, sensing.bearing, flags)
        d = self.last = hold(p, self._held, d, sensing.bearing) if p.decision_ticks > 1 else d
        left, right = (d.duty_left, d.duty_right) if self.trim is None else self.trim.apply(d.duty_left, d.duty_right)
        return left / self._pwm, right / self._pwm

    def memory_bytes(self) -> int:
        p = self.pipeline
        table = p.n_states * p.n_actions * (1 if self.quantized else 4)
        lut = 2 * len(p.lut)
        duties = 2 * 2 * p.n_actions
        edges = sum(2 * len(f.edges) for f in p.encoder.features)
        learned = (2 if self.trim else 0) + (4 if self.floor else 0)
        return table + lut + duties + edges + (4 if p.reflex_gain_q8 else 0) + learned
