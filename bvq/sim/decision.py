"""One decision of the Q-BV: an action held for ``ticks`` 20 ms ticks, and the reward it earns.

Written once because the trainer (:mod:`bvq.learn.qlearn`) and the Gymnasium-style env
(:mod:`bvq.sim.env`) must step and price the world the same way, or the learner would optimise
another robot than the one the env hands out. The state and the action are taken at the first
tick; a BV reflex, if the pipeline has one, recomputes the duty from the current distances on
every tick (as the robot does). The reward is ``step`` once, plus ``collision`` per new contact
on each tick, plus ``goal`` once the robot is truly inside the goal zone, summed in that order
(the trainer's bytes depend on the float order). The decision, and the episode, end there; or
when the board stops before it (its odometry believes it has arrived: a failure, no goal
reward); or at the world's step cap.

Learning ends at the zone's edge, not at the board's stop, on purpose: inside the zone the board
drives on to its stop radius or its closest approach to the goal, and a table rewarded at that
stop learns that *not* homing in stops sooner (a pass at 150 mm ends the episode before a run to
50 mm does). The states inside the zone are the open-field states (nothing near, goal ahead), so
the lesson spreads to the whole arena and the robot stops steering for goals: measured with the
memory gate, 48 % of unseen layouts instead of 96 % (docs/training.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from bvq.pipeline import reference
from bvq.pipeline.spec import Pipeline
from bvq.sim.world import Sensing

#: ``decide(sensing, action) -> (sensing after the decision, reward, new contacts, episode over)``
Decide = Callable[[Sensing, int], tuple[Sensing, float, int, bool]]


@dataclass(frozen=True)
class RewardConfig:
    """Rewards per decision step (paper: +10 goal, -5 per collision, -0.1 per step)."""

    goal: float = 10.0
    """Once, on the step that enters the goal zone (truly: the world's distance)."""
    collision: float = -5.0
    """Per contact event that began during the step."""
    step: float = -0.1
    """Per decision step (one env.step, whatever decision_ticks is)."""


def decision_step(world, pipeline: Pipeline | None = None, ticks: int = 1,
                  rewards: RewardConfig = RewardConfig(), meter=None) -> Decide:
    """The :data:`Decide` function for ``world`` (driven through ``pipeline``, default the world's).

    A closure, not a method: it is the trainer's innermost loop, so its constants are bound once.
    ``meter`` (a :class:`bvq.sim.energy.EnergyMeter`), if given, integrates every tick.
    """
    p = pipeline if pipeline is not None else world.pipeline
    pwm = float(p.target.pwm_max)
    # Wheel commands per action without a reflex do not depend on the distances: precompute.
    fixed = None if p.reflex_gain_q8 else [(left / pwm, right / pwm) for left, right in p.duties]
    r_step, r_coll, r_goal = rewards.step, rewards.collision, rewards.goal
    max_steps = world.max_steps
    step, sense, duty, in_zone = world.step, world.sense, reference.duty, world.in_goal_zone
    meter_update = meter.update if meter is not None else None

    def decide(sens: Sensing, a: int) -> tuple[Sensing, float, int, bool]:
        r = r_step
        new = 0
        reached = False
        if fixed is not None:
            left, right = fixed[a]
        for t in range(ticks):
            if fixed is None:  # the reflex acts on every tick's distances, as on the robot
                if t:
                    sens = sense()
                dl, dr = duty(p, a, sens.mm_left, sens.mm_right, sens.bearing)
                left, right = dl / pwm, dr / pwm
            tick = step(left, right)
            if meter_update is not None:
                meter_update(world)
            if tick.new_collisions:
                new += tick.new_collisions
                r += r_coll * tick.new_collisions
            if in_zone():
                reached = True
                r += r_goal
                break
            if tick.reached:  # the board stopped outside the zone
                reached = True
                break
            if world.steps >= max_steps:
                break
        return sense(), r, new, reached

    return decide
