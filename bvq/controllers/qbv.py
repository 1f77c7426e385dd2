"""The Q-learning BV: decides through the integer pipeline reference, exactly as the firmware.

Every ``decision_ticks`` control ticks it calls :func:`bvq.pipeline.reference.decide` on the
raw ADC counts, the uint16 goal bearing and the flags, and holds the resulting duty until the
next decision (``decision_ticks = 1`` decides every 20 ms tick); a BV reflex, if the pipeline
has one, still recomputes the duty from each tick's distances in between. The table is either the float
Q-table of the policy file or its int8 quantization (what the robot stores).
"""

from __future__ import annotations

from typing import Sequence

from bvq.boards import DEFAULT_BOARD, target_of
from bvq.controllers.base import Controller
from bvq.pipeline import reference
from bvq.pipeline.policy import Policy
from bvq.pipeline.quantize import quantize
from bvq.pipeline.spec import Pipeline


class QBV(Controller):
    knows = "two IR ranges + goal bearing"

    def __init__(self, pipeline: Pipeline, q: Sequence[Sequence[float]], decision_ticks: int = 1,
                 quantized: bool = False, name: str = "Q-BV"):
        self.pipeline = pipeline
        self.quantized = quantized
        self.q = [list(r) for r in (quantize(q).q8 if quantized else q)]
        self.decision_ticks = max(1, int(decision_ticks))
        self.name = name + (" (int8)" if quantized else "")
        if any(f.kind == "contact" for f in pipeline.encoder.features):
            self.knows = "two IR ranges + goal bearing + contact flag"
        self._pwm = float(pipeline.target.pwm_max)
        self._tick = 0
        self._out = (0.0, 0.0)
        self.last: reference.Decision | None = None

    @classmethod
    def from_policy(cls, policy: Policy, quantized: bool = False, target: str = DEFAULT_BOARD) -> QBV:
        return cls(policy.pipeline(target_of(target)), policy.q, policy.decision_ticks, quantized)

    def reset(self, world) -> None:
        self._tick = 0
        self.last = None

    def act(self, world, sensing) -> tuple[float, float]:
        p = self.pipeline
        if self._tick % self.decision_ticks == 0:
            d = reference.decide(p, self.q, sensing.adc_left, sensing.adc_right, sensing.bearing, sensing.flags)
            self.last = d
            self._out = (d.duty_left / self._pwm, d.duty_right / self._pwm)
        elif p.reflex_gain_q8:  # between decisions the reflex still follows the distances
            dl, dr = reference.duty(p, self.last.action, sensing.mm_left, sensing.mm_right)
            self._out = (dl / self._pwm, dr / self._pwm)
        self._tick += 1
        return self._out

    def memory_bytes(self) -> int:
        p = self.pipeline
        table = p.n_states * p.n_actions * (1 if self.quantized else 4)
        lut = 2 * len(p.lut)
        duties = 2 * 2 * p.n_actions
        edges = sum(2 * len(f.edges) for f in p.encoder.features)
        return table + lut + duties + edges + (4 if p.reflex_gain_q8 else 0)
