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
update, as a board that is reset. On a robot with encoders the wheel trim
(:mod:`bvq.pipeline.trim`) closes its window on each decision tick and scales every tick's duties;
a board that learns its Sharp floor (:mod:`bvq.pipeline.sensor_floor`) reads every tick's codes
through it, and its memory stage with them.

Learning episodes run on training layouts (never an evaluation layout), drawn with the run's
seed; the table, the generator, the trim and the floors carry over from one episode to the next,
as on the board.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Callable

import numpy as np

from bvq.boards import target_of
from bvq.learn import layouts
from bvq.pipeline import learner as fx
from bvq.pipeline import reference, tick
from bvq.pipeline.spec import Pipeline
from bvq.robot.profile import trim_params


@dataclass(frozen=True)
class EpisodeStats:
    success: bool
    collisions: int
    steps: int
    updates: int  #: updates made this episode


def episode(world, p: Pipeline, on: tick.Online, seed: int, layout: int) -> EpisodeStats:
    """One learning episode; ``on`` (the board's learner: table, generator, wheel trim, Sharp
    floor) is updated in place. Each tick is the board's learning stage
    (:func:`bvq.pipeline.tick.learn_hold`), its wheel trim (:meth:`bvq.pipeline.tick.Online.drive`)
    and, when it learns the floor, its own memory stage on the codes the floor corrects."""
    sens = world.reset(seed, layout)
    learning, board = on.learning, world.board
    learning.begin()
    on.trim.start(board.count_l, board.count_r)
    held, odo, memory = tick.Hold(), board.odo, tick.Memory()
    pwm = float(p.target.pwm_max)
    encode, duty, stage, drive = reference.encode, reference.duty, tick.learn_hold, on.drive
    max_steps = world.max_steps
    before = learning.updates
    while world.steps < max_steps and not world.reached:
        learning.see(sens.flags)
        deciding = not held.left
        if on.fp is not None:
            sens = _floored(p, on, memory, (world.mm_table, world.mm_table_right), sens, deciding)
        # the state is read on decision ticks only (the hold has run out): the rest never use it
        s = encode(p, sens.mm_left, sens.mm_right, sens.bearing, sens.flags) if deciding else 0
        a = stage(p, on, held, s, odo.last_d2, False, False)
        dl, dr = drive(deciding, (board.count_l, board.count_r), duty(p, a, sens.mm_left, sens.mm_right, sens.bearing),
                       False)
        world.step(dl / pwm, dr / pwm)
        sens = world.sense()
    if world.reached:
        learning.see(sens.flags)
        if on.fp is not None:
            sens = _floored(p, on, memory, (world.mm_table, world.mm_table_right), sens, False)  # arrived
        stage(p, on, held, encode(p, sens.mm_left, sens.mm_right, sens.bearing, sens.flags), odo.last_d2, True, True)
    return EpisodeStats(bool(world.success), int(world.collisions), int(world.steps),
                        (learning.updates - before) & 0xFFFFFFFF)


def _floored(p: Pipeline, on: tick.Online, memory: tick.Memory, mm_tables, sens, deciding: bool):
    """This tick's sensing as a board that learns its Sharp floor reads it: the corrected codes'
    distances (each Sharp through its own table), and the memory stage's flag from them (the
    world's is from the raw codes)."""
    c_l, c_r = on.read(sens.adc_left, sens.adc_right, deciding)
    blocked = tick.memory_update(p, memory, c_l, c_r, sens.bearing)
    return sens._replace(mm_left=mm_tables[0][c_l], mm_right=mm_tables[1][c_r],
                         flags=(sens.flags & ~reference.FLAG_BLOCKED) | blocked)


def learn(world, p: Pipeline, on: tick.Online, episodes: int, seed: int,
          on_episode: Callable[[int, EpisodeStats], None] | None = None) -> list[EpisodeStats]:
    """``episodes`` learning episodes on training layouts drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    out = []
    for ep in range(episodes):
        world_seed = int(rng.integers(0, layouts.EVAL_BASE))
        layout = int(rng.integers(0, layouts.EVAL_BASE))
        st = episode(world, p, on, world_seed, layout)
        out.append(st)
        if on_episode is not None:
            on_episode(ep, st)
    return out


def table_rows(lp: fx.LearnParams, q: list[int]) -> list[list[float]]:
    """The live table in reward units, one row per state (:func:`bvq.pipeline.learner.table_rows`)."""
    return fx.table_rows(lp.n_actions, q)


def start(policy, lp_kw: dict, zeros: bool, robot=None, rng_seed: int = fx.RNG_SEED) -> tuple[fx.LearnParams, tick.Online]:
    """The board's learner as it boots with ``policy`` exported: its int8 table scaled (or zeros);
    with a ``robot``, its wheel trim (``lp_kw["trim"]``, default on, if it has encoders) and its
    Sharp floors (``lp_kw["floor"]``, default on), as ``bvq export --online-learning`` does."""
    kw = dict(lp_kw)
    trims, floors = kw.pop("trim", True), kw.pop("floor", True)
    lp, q8 = fx.boot(policy.q, zeros, **kw)
    tp = fp = None
    if robot is not None:
        target = target_of(robot.board.name)
        tp = trim_params(robot, target.pwm_max, policy.decision_ticks) if trims else None
        fp = tick.floor_params(target) if floors else None
    on = tick.Online.start(lp, q8, tp, fp)
    on.learning.rng = rng_seed
    return lp, on


def learned_policy(policy, lp: fx.LearnParams, learning: fx.Learning, info: dict):
    """``policy`` with the live table in place of its own, the learning recorded beside its training."""
    return replace(policy, q=table_rows(lp, learning.q), training={**policy.training, "online": info})


def adapt(policy, world, episodes: int, seed: int, lp_kw: dict | None = None, zeros: bool = False,
          on_episode=None):
    """``(policy after learning, per-episode stats)``: ``episodes`` of the board's learner in ``world``
    from ``policy``'s exported table; the same arguments give the same bytes."""
    p = world.pipeline
    lp, on = start(policy, lp_kw or {}, zeros, world.robot)
    stats = learn(world, p, on, episodes, seed, on_episode)
    info = {"learner": "fixed", "episodes": episodes, "seed": seed, "start": "zeros" if zeros else "int8",
            "params": asdict(lp), "updates": on.learning.updates,
            "success_rate": round(sum(s.success for s in stats) / max(1, len(stats)), 4)}
    if on.tp is not None:
        info["trim"] = {"t": on.trim.t, "params": asdict(on.tp)}
    if on.fp is not None:
        info["floor"] = {"f": list(on.floor.f), "params": asdict(on.fp)}
    return learned_policy(policy, lp, on.learning, info), stats


def log_csv(stats: list[EpisodeStats]) -> str:
    """The learning run's per-episode log (what ``bvq train --learner fixed --log`` writes)."""
    return "episode,success,collisions,steps,updates\n" + "".join(
        f"{i},{int(x.success)},{x.collisions},{x.steps},{x.updates}\n" for i, x in enumerate(stats))
