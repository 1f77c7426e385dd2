"""A decision pipeline bound to a target: every integer the reference and the C need."""

from __future__ import annotations

from dataclasses import dataclass

from bvq.pipeline import encoders as enc
from bvq.pipeline.actions import ActionSet, Reflex, get_action_set, round_half_away
from bvq.pipeline.lut import build_lut, lut_shift
from bvq.pipeline.targets import Target


@dataclass(frozen=True)
class Pipeline:
    encoder: enc.Encoder
    actions: ActionSet
    reflex: Reflex | None
    target: Target
    lut: tuple[int, ...]
    lut_shift: int
    duties: tuple[tuple[int, int], ...]  #: (left, right) duty counts per action, signed
    reflex_gain_q8: int
    reflex_range_mm: int

    @property
    def n_states(self) -> int:
        return self.encoder.n_states

    @property
    def n_actions(self) -> int:
        return len(self.actions.actions)


def build_pipeline(
    encoder: str = "paper",
    actions: str = "paper",
    reflex: Reflex | None = None,
    *,
    target: Target,
) -> Pipeline:
    """Resolve names into the integer tables of one pipeline for one board's ADC and PWM
    (``bvq.boards.get_board(name).target``)."""
    e = enc.get_encoder(encoder)
    enc.validate(e)
    a = get_action_set(actions)
    t = target
    duties = tuple(
        (round_half_away(x.left * t.pwm_max), round_half_away(x.right * t.pwm_max)) for x in a.actions
    )
    return Pipeline(
        encoder=e,
        actions=a,
        reflex=reflex,
        target=t,
        lut=build_lut(t),
        lut_shift=lut_shift(t),
        duties=duties,
        reflex_gain_q8=reflex.gain_q8(t.pwm_max) if reflex else 0,
        reflex_range_mm=reflex.range_mm if reflex else 0,
    )
