"""A named variant trained into a policy: the one code path of ``bvq train``, ``bvq experiment``
and the variant sweep, so the same seed gives the same policy bytes from all three."""

from __future__ import annotations

from bvq.learn import layouts, qlearn
from bvq.learn.variants import Variant, get_variant, training_configs
from bvq.pipeline.policy import Policy
from bvq.robot import DEFAULT as DEFAULT_ROBOT
from bvq.robot import RobotProfile
from bvq.settings import to_dict
from bvq.sim.config import apply_overrides, config_to_dict, load_config
from bvq.sim.units import FACTORS, draw, narrowed
from bvq.sim.world import World


def prepare(scenario: str, episodes: int, seed: int, variant_name: str | Variant | None, toml: str | None,
            stop_at_plateau: bool = False, robot: RobotProfile = DEFAULT_ROBOT, randomize: int = 0,
            factors: tuple[str, ...] = FACTORS):
    """Resolve and check everything training needs, before any episode runs.

    Each training world is reset once on the first training layout, so an impossible maze
    fails here with one line instead of in the middle of a progress bar. ``randomize``: that many
    units drawn from the spread's training range (R, :mod:`bvq.sim.units`, seeded by ``seed``), one
    world each per stage, the episodes taking them in turn; ``factors``: the parts those units vary
    (the others nominal), so a Sharp-only spread can be trained apart from the wheels'.
    """
    variant = variant_name if isinstance(variant_name, Variant) else get_variant(variant_name)
    cfg = load_config(scenario, toml)
    tcfg = variant.train_config(episodes, stop_at_plateau)
    pipe = variant.pipeline(robot.board.name)
    realities = [{"reality": u.reality()} for u in draw(randomize, seed, "R", factors)] or [{}]
    worlds = [World(apply_overrides(c, r) if r else c, pipeline=pipe, robot=robot)
              for c in training_configs(variant, cfg) for r in realities]
    for w in worlds:
        w.reset(0, layouts.train_layout(seed))
    return variant, cfg, tcfg, pipe, worlds


def train_policy(scenario: str, episodes: int, seed: int, variant_name: str | Variant | None,
                 toml: str | None, stop_at_plateau: bool = False, on_episode=None, prepared=None,
                 robot: RobotProfile = DEFAULT_ROBOT, randomize: int = 0, factors: tuple[str, ...] = FACTORS):
    """Train and return ``(policy, result, variant)`` for ``robot``; raises BvqError on bad input.
    ``randomize``: over that many units of the training range varying ``factors`` (:func:`prepare`)."""
    variant, cfg, tcfg, pipe, worlds = prepared or prepare(scenario, episodes, seed, variant_name, toml,
                                                           stop_at_plateau, robot, randomize, factors)
    result = qlearn.train(worlds, pipe, tcfg, seed, on_episode=on_episode, per_stage=max(1, randomize))
    training = {
        "seed": seed,
        "episodes": episodes,
        "scenario": scenario,
        "decision_ticks": tcfg.decision_ticks,
        "board": robot.board.name,
        "train_config": {k: getattr(tcfg, k) for k in sorted(tcfg.__dataclass_fields__)},
        "variant": variant.describe(),
        "result": result.summary(tcfg.window),
    }
    if randomize:
        training["randomize"] = {"units": randomize, "kind": "R", "seed": seed}
        if narrowed(factors) is not None:  # absent when all vary: earlier policy records stay the same
            training["randomize"]["factors"] = list(factors)
    policy = Policy(
        q=[[float(v) for v in row] for row in result.q],
        encoder=variant.encoder,
        actions=variant.actions,
        reflex=variant.reflex,
        variant=variant.name,
        robot=to_dict(robot),
        config={"scenario": scenario, "sim": config_to_dict(cfg)},
        training=training,
    )
    return policy, result, variant
