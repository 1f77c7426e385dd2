"""Action sets (wheel PWM fractions) and the optional BV reflex layer on the output stage."""

from __future__ import annotations

import re
from dataclasses import dataclass

from bvq.errors import BvqError


@dataclass(frozen=True)
class Action:
    name: str
    left: float  #: PWM fraction of full scale, -1..1 (negative drives backwards)
    right: float
    goal: float = 0.0
    """The classical BV's goal bias: turn towards the goal by this PWM fraction when it is 90 deg
    or more off the nose, less towards the nose and near obstacles (needs a reflex: the bias fades
    over its range; :func:`bvq.pipeline.reference.goal_turn`)."""


@dataclass(frozen=True)
class ActionSet:
    name: str
    actions: tuple[Action, ...]
    doc: str


@dataclass(frozen=True)
class Reflex:
    """Crossed inhibitory BV reflex added after the action (the "Q-learning enhanced BV").

    Each wheel's duty is reduced by ``gain`` (PWM fraction per metre) times the proximity
    ``max(0, range_mm - d)`` seen by the opposite sensor: an obstacle on the left slows the
    right wheel and the robot turns right, away from it.
    """

    gain: float  #: PWM fraction of full scale per metre of proximity
    range_mm: int  #: proximity starts below this distance

    def gain_q8(self, pwm_max: int) -> int:
        """Integer gain in duty counts per mm, Q8 fixed point, for a target's PWM scale."""
        return round_half_away(self.gain * pwm_max * 256 / 1000)


#: The classical BV's gains (tuned by grid search: bvq.controllers.classical_bv), shared by the
#: float baseline and the integer ``gate`` actions: base duty, goal bias at 90 deg, crossed
#: inhibition at contact and the range it starts at.
BV_BASE, BV_GOAL, BV_INH, BV_RANGE_MM = 0.8, 0.1, 1.8, 600
#: the classical BV's inhibition as a reflex: 1.8 of full scale over 0.6 m, 3.0 per metre
BV_REFLEX = Reflex(BV_INH * 1000 / BV_RANGE_MM, BV_RANGE_MM)


def round_half_away(x: float) -> int:
    """Round to nearest, halves away from zero (what C's ``lround`` does)."""
    return int(x + 0.5) if x >= 0 else -int(-x + 0.5)


def _gate(name: str, base: float, goal: float) -> ActionSet:
    return ActionSet(
        name,
        (Action("bv", base, base, goal=goal), Action("bv_no_goal", base, base)),
        "with the BV reflex underneath (BV_REFLEX), the classical BV itself and the same BV with "
        "its goal bias off: a learned gate over the BV, whose zero table (ties to action 0) is the BV",
    )


#: the gate over a classical BV of another base duty and goal bias (a robot's own tuned gains,
#: bvq.learn.tune): the name carries them, so a policy file names its action set as before
GATE_FAMILY = re.compile(r"gate-b(0\.\d{1,3}|1)-g(0\.\d{1,3}|0|1)\Z")


def gate_name(base: float, goal: float) -> str:
    """The action-set name of the gate over a BV with these gains ("gate" for the shipped ones)."""
    if (base, goal) == (BV_BASE, BV_GOAL):
        return "gate"
    name = f"gate-b{round(base, 3):g}-g{round(goal, 3):g}"
    if not GATE_FAMILY.match(name) or not 0 < base <= 1:
        raise BvqError(f"BV gains base {base:g}, goal {goal:g}: a gate needs 0 < base <= 1 and 0 <= goal <= 1")
    return name


ACTION_SETS: dict[str, ActionSet] = {
    s.name: s
    for s in (
        ActionSet(
            "paper",
            (
                Action("forward", 0.8, 0.8),
                Action("slight_left", 0.5, 0.8),
                Action("slight_right", 0.8, 0.5),
                Action("sharp_left", 0.3, 0.8),
            ),
            "the paper's four primitives; its only sharp turn goes left",
        ),
        ActionSet(
            "both-sharp",
            (
                Action("forward", 0.8, 0.8),
                Action("slight_left", 0.5, 0.8),
                Action("slight_right", 0.8, 0.5),
                Action("sharp_left", 0.3, 0.8),
                Action("sharp_right", 0.8, 0.3),
            ),
            "the paper's set plus the mirror sharp right turn",
        ),
        ActionSet(
            "spin-reverse",
            (
                Action("forward", 0.8, 0.8),
                Action("slight_left", 0.5, 0.8),
                Action("slight_right", 0.8, 0.5),
                Action("spin_left", -0.5, 0.5),
                Action("spin_right", 0.5, -0.5),
                Action("reverse", -0.5, -0.5),
            ),
            "forward, slight turns, turns on the spot and reverse (needs H-bridge direction pins)",
        ),
        ActionSet(
            "veer-slow",
            (
                Action("forward", 0.8, 0.8),
                Action("slow", 0.4, 0.4),
                Action("veer_left", 0.7, 0.9),
                Action("veer_right", 0.9, 0.7),
                Action("slight_left", 0.5, 0.8),
                Action("slight_right", 0.8, 0.5),
            ),
            "for a BV reflex underneath: forward, half speed, gentle veers (the classical BV's goal "
            "bias) and the paper's slight turns, both ways",
        ),
        _gate("gate", BV_BASE, BV_GOAL),
        ActionSet(
            "veer",
            (
                Action("forward", 0.8, 0.8),
                Action("slow", 0.4, 0.4),
                Action("veer_left", 0.7, 0.9),
                Action("veer_right", 0.9, 0.7),
            ),
            "for a BV reflex underneath: forward, half speed and gentle veers only; all avoidance "
            "steering is left to the reflex",
        ),
    )
}


def get_action_set(name: str) -> ActionSet:
    if name in ACTION_SETS:
        return ACTION_SETS[name]
    m = GATE_FAMILY.match(name) if isinstance(name, str) else None
    if m and float(m[1]) > 0:
        return _gate(name, float(m[1]), float(m[2]))
    raise BvqError(f"unknown action set {name!r} (choose from {', '.join(ACTION_SETS)}, "
                   "or gate-b<base>-g<goal> for a gate over a BV with its own gains)")
