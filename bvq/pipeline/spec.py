"""A decision pipeline bound to a target: every integer the reference and the C need."""

from __future__ import annotations

from dataclasses import dataclass, replace

from bvq.pipeline import encoders as enc
from bvq.pipeline.actions import ActionSet, Reflex, get_action_set, round_half_away
from bvq.pipeline.lut import build_lut, lut_shift
from bvq.errors import BvqError
from bvq.pipeline.sharp import Curve
from bvq.pipeline.targets import Target

MAX_DECISION_TICKS = 255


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
    decision_ticks: int = 1
    """Control ticks per decision: the action chosen on the first is held for the rest, the
    reflex still following each tick's distances (:func:`bvq.pipeline.tick.hold`)."""
    goal_q: tuple[int, ...] = ()
    """Per action, the goal bias's integer gain (:func:`bvq.pipeline.reference.goal_turn`);
    () when no action has one."""
    goal_shift: int = 0
    memory: enc.Feature | None = None
    """The encoder's memory feature (:func:`bvq.pipeline.tick.memory_update`), if it has one."""
    lut_right: tuple[int, ...] = ()
    """The right Sharp's own LUT when its unit reads unlike the left's (:func:`with_units`); ():
    ``lut`` serves both."""

    @property
    def n_states(self) -> int:
        return self.encoder.n_states

    @property
    def n_actions(self) -> int:
        return len(self.actions.actions)

    @property
    def luts(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """(left, right): the LUT each sensor's codes are read through."""
        return self.lut, self.lut_right or self.lut


def with_units(p: Pipeline, left: Curve | None, right: Curve | None) -> Pipeline:
    """``p`` reading each Sharp through its own unit's LUT (None: the typical unit's); one table
    when the two come out the same, so an uncalibrated robot's pipeline is unchanged."""
    lut_l, lut_r = build_lut(p.target, left), build_lut(p.target, right)
    return replace(p, lut=lut_l, lut_right=() if lut_r == lut_l else lut_r)


def build_pipeline(
    encoder: str = "paper",
    actions: str = "paper",
    reflex: Reflex | None = None,
    *,
    target: Target,
    decision_ticks: int = 1,
) -> Pipeline:
    """Resolve names into the integer tables of one pipeline for one board's ADC and PWM
    (``bvq.boards.get_board(name).target``)."""
    if not 1 <= decision_ticks <= MAX_DECISION_TICKS:
        raise ValueError(f"decision_ticks {decision_ticks} must be 1..{MAX_DECISION_TICKS} (the board counts it in 8 bits)")
    e = enc.get_encoder(encoder)
    enc.validate(e)
    a = get_action_set(actions)
    t = target
    duties = tuple(
        (round_half_away(x.left * t.pwm_max), round_half_away(x.right * t.pwm_max)) for x in a.actions
    )
    goal_q, goal_shift = goal_gains(a, reflex, t.pwm_max)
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
        decision_ticks=decision_ticks,
        goal_q=goal_q,
        goal_shift=goal_shift,
        memory=enc.memory_of(e),
    )


#: the goal bias's inputs: the nearer distance in 4 mm steps, the bearing's size in 128ths of 90 deg
GOAL_W_SHIFT, GOAL_G_SHIFT, GOAL_G_MAX = 2, 7, 16384


def goal_gains(a: ActionSet, reflex: Reflex | None, pwm_max: int) -> tuple[tuple[int, ...], int]:
    """Integer gains ``k`` (0..255) and one shift ``s`` with ``(((w * g) >> 8) * k) >> s`` =
    goal * pwm_max at w, g full scale (``w = range >> 2``, ``g = 128``): two 8 x 8 products on
    an AVR; ``s`` as large as keeps every ``k`` in a byte."""
    if not any(x.goal for x in a.actions):
        return (), 0
    if reflex is None:
        raise BvqError(f"action set {a.name!r}: a goal bias fades over the reflex's range: give it a reflex")
    if any(x.goal < 0 for x in a.actions):
        raise BvqError(f"action set {a.name!r}: a goal bias turns towards the goal (goal >= 0)")
    full = ((reflex.range_mm >> GOAL_W_SHIFT) * (GOAL_G_MAX >> GOAL_G_SHIFT)) >> 8
    if not (0 < full and reflex.range_mm >> GOAL_W_SHIFT <= 255):
        raise BvqError(f"reflex range {reflex.range_mm} mm: a goal bias needs 8..1023 mm")
    top = max(x.goal for x in a.actions) * pwm_max
    s = 15
    while s > 0 and round_half_away(top * (1 << s) / full) > 255:
        s -= 1
    return tuple(round_half_away(x.goal * pwm_max * (1 << s) / full) for x in a.actions), s
