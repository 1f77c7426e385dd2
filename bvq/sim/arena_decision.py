"""One joint decision of every robot in an arena: each robot's action held for ``ticks`` ticks,
and the reward each earns: :mod:`bvq.sim.decision`'s rule for each robot, the robots ticking
together (:class:`bvq.sim.arena.Arena`).

Per robot the reward is ``step`` once, plus ``collision`` per new contact event on each tick
(a robot-robot contact is an event for both), plus ``goal`` once it is truly inside its goal
zone. A robot whose episode ends during the decision (in its zone, or its board stopped short)
stands still, duty 0, for the rest of it and after: a parked robot is an obstacle to the others.
With ``shared``, every robot that decided gets the mean of their rewards (a team reward, the
paper's future work), so a robot is paid for the others' goals and charged for their contacts.
"""

from __future__ import annotations

from typing import Callable, Sequence

from bvq.pipeline import reference
from bvq.sim.decision import RewardConfig
from bvq.sim.world import Sensing

STOP = (0.0, 0.0)

#: ``decide(sensings, actions) -> (sensings, rewards, new contacts, episode over)``, per robot;
#: ``actions[k]`` is None for a robot whose episode is over (it stands still)
ArenaDecide = Callable[[Sequence[Sensing], Sequence[int | None]],
                       tuple[list[Sensing], list[float], list[int], list[bool]]]


def _wheels(pipe):
    """Each action's PWM fractions when they do not depend on the distances (no reflex), else None."""
    pwm = float(pipe.target.pwm_max)
    return None if pipe.reflex_gain_q8 else [(left / pwm, right / pwm) for left, right in pipe.duties]


def arena_decision(arena, ticks: int = 1, rewards: RewardConfig = RewardConfig(), shared: bool = False) -> ArenaDecide:
    """The :data:`ArenaDecide` of ``arena``, each robot through its own world's pipeline."""
    worlds = arena.worlds
    n = len(worlds)
    pipes = [w.pipeline for w in worlds]
    fixed = [_wheels(p) for p in pipes]
    pwms = [float(p.target.pwm_max) for p in pipes]
    r_step, r_coll, r_goal = rewards.step, rewards.collision, rewards.goal
    duty = reference.duty

    def wheels(k: int, a: int, s: Sensing) -> tuple[float, float]:
        if fixed[k] is not None:
            return fixed[k][a]
        dl, dr = duty(pipes[k], a, s.mm_left, s.mm_right, s.bearing)
        return dl / pwms[k], dr / pwms[k]

    def decide(sensings, actions):
        r = [0.0 if a is None else r_step for a in actions]
        new = [0] * n
        over = [False] * n
        live = [a is not None for a in actions]
        for t in range(ticks):
            sens = sensings if t == 0 else arena.sense()
            arena_ticks = arena.step([wheels(k, actions[k], sens[k]) if live[k] else STOP for k in range(n)])
            for k in range(n):
                if not live[k]:
                    continue
                tick, w = arena_ticks[k], worlds[k]
                if tick.new_collisions:
                    new[k] += tick.new_collisions
                    r[k] += r_coll * tick.new_collisions
                if w.in_goal_zone():
                    r[k] += r_goal
                    live[k] = False
                    over[k] = True
                elif tick.reached:  # the board stopped outside the zone
                    live[k] = False
                    over[k] = True
                elif w.steps >= w.max_steps:
                    live[k] = False
            if not any(live):
                break
        if shared:
            deciders = [k for k in range(n) if actions[k] is not None]
            team = sum(r[k] for k in deciders) / max(1, len(deciders))
            r = [team if actions[k] is not None else 0.0 for k in range(n)]
        return arena.sense(), r, new, over

    return decide
