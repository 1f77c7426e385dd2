"""Learning on the robot, in the simulator: the board's fixed-point learner
(:mod:`bvq.pipeline.learner`) driven tick by tick by what the board senses, so a table learned
here is the table the board would learn on the same episodes.

Each tick, in the board's order: the contact flag (bumper) is latched for the decision under
way; at a decision tick (the first of an episode and every ``decision_ticks``-th after it) the
state is encoded, the goal's distance taken from the board's own odometry
(``isqrt`` of its squared distance, at most 65535 mm), the decision that ends here updated and
the next one chosen epsilon-greedily; the duty is :func:`bvq.pipeline.reference.duty` on this
tick's distances (the reflex acts every tick). When the board arrives (its odometric stop) the
last decision is updated as terminal. An episode cut by the step cap is left without a last
update, as a board that is reset.

Learning episodes run on training layouts (never an evaluation layout), drawn with the run's
seed; the table and the generator carry over from one episode to the next, as on the board.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from bvq.learn import layouts
from bvq.pipeline import learner as fx
from bvq.pipeline import reference, tick
from bvq.pipeline.spec import Pipeline


@dataclass(frozen=True)
class EpisodeStats:
    success: bool
    collisions: int
    steps: int
    updates: int  #: updates made this episode


def episode(world, p: Pipeline, lp: fx.LearnParams, learning: fx.Learning, seed: int, layout: int) -> EpisodeStats:
    """One learning episode; ``learning`` (the board's table and generator) is updated in place.
    Each tick is the board's learning stage (:func:`bvq.pipeline.tick.learn_hold`)."""
    sens = world.reset(seed, layout)
    learning.begin()
    on, held, odo = tick.Online(lp, learning), tick.Hold(), world.board.odo
    pwm = float(p.target.pwm_max)
    encode, duty, stage = reference.encode, reference.duty, tick.learn_hold
    max_steps = world.cfg.max_steps
    before = learning.updates
    while world.steps < max_steps and not world.reached:
        learning.see(sens.flags)
        # the state is read on decision ticks only (the hold has run out): the rest never use it
        s = 0 if held.left else encode(p, sens.mm_left, sens.mm_right, sens.bearing, sens.flags)
        a = stage(p, on, held, s, odo.last_d2, False, False)
        dl, dr = duty(p, a, sens.mm_left, sens.mm_right, sens.bearing)
        world.step(dl / pwm, dr / pwm)
        sens = world.sense()
    if world.reached:
        learning.see(sens.flags)
        stage(p, on, held, encode(p, sens.mm_left, sens.mm_right, sens.bearing, sens.flags), odo.last_d2, True, True)
    return EpisodeStats(bool(world.success), int(world.collisions), int(world.steps),
                        (learning.updates - before) & 0xFFFFFFFF)


def learn(world, p: Pipeline, lp: fx.LearnParams, learning: fx.Learning, episodes: int, seed: int,
          on_episode: Callable[[int, EpisodeStats], None] | None = None) -> list[EpisodeStats]:
    """``episodes`` learning episodes on training layouts drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    out = []
    for ep in range(episodes):
        world_seed = int(rng.integers(0, layouts.EVAL_BASE))
        layout = int(rng.integers(0, layouts.EVAL_BASE))
        st = episode(world, p, lp, learning, world_seed, layout)
        out.append(st)
        if on_episode is not None:
            on_episode(ep, st)
    return out


def table_rows(lp: fx.LearnParams, q: list[int]) -> list[list[float]]:
    """The live table in reward units, one row per state (:func:`bvq.pipeline.learner.table_rows`)."""
    return fx.table_rows(lp.n_actions, q)


def start(policy, lp_kw: dict, zeros: bool, rng_seed: int = fx.RNG_SEED) -> tuple[fx.LearnParams, fx.Learning]:
    """The board's learner as it boots with ``policy`` exported: its int8 table scaled (or zeros)."""
    lp, q8 = fx.boot(policy.q, zeros, **lp_kw)
    return lp, fx.Learning(fx.start_table(lp, q8), rng=rng_seed)


def learned_policy(policy, lp: fx.LearnParams, learning: fx.Learning, info: dict):
    """``policy`` with the live table in place of its own, the learning recorded beside its training."""
    from dataclasses import replace

    return replace(policy, q=table_rows(lp, learning.q), training={**policy.training, "online": info})


def adapt(policy, world, episodes: int, seed: int, lp_kw: dict | None = None, zeros: bool = False,
          on_episode=None):
    """``(policy after learning, per-episode stats)``: ``episodes`` of the board's learner in ``world``
    from ``policy``'s exported table; the same arguments give the same bytes."""
    from dataclasses import asdict

    p = world.pipeline
    lp, learning = start(policy, lp_kw or {}, zeros)
    stats = learn(world, p, lp, learning, episodes, seed, on_episode)
    info = {"learner": "fixed", "episodes": episodes, "seed": seed, "start": "zeros" if zeros else "int8",
            "params": asdict(lp), "updates": learning.updates,
            "success_rate": round(sum(s.success for s in stats) / max(1, len(stats)), 4)}
    return learned_policy(policy, lp, learning, info), stats


def log_csv(stats: list[EpisodeStats]) -> str:
    """The learning run's per-episode log (what ``bvq train --learner fixed --log`` writes)."""
    return "episode,success,collisions,steps,updates\n" + "".join(
        f"{i},{int(x.success)},{x.collisions},{x.steps},{x.updates}\n" for i, x in enumerate(stats))
