"""The multi-robot study's units of work (:mod:`bvq.experiments.multi`): an arena training run
(:func:`bvq.learn.multi.train_arena`) and an arena trial (N robots, one seeded episode), as
JSON-able specs for the experiment runner (:mod:`bvq.experiments.runner`), which dispatches
them through :func:`bvq.experiments.trials.run`."""

from __future__ import annotations

import dataclasses
import json

from bvq.controllers.arena_episode import run_arena_episode
from bvq.controllers.qbv import QBV
from bvq.experiments.registry import controllers_in_arena
from bvq.learn.multi import train_arena
from bvq.learn.qlearn import TrainConfig
from bvq.learn.variants import DEFAULT_VARIANT, get_variant
from bvq.robot import from_dict
from bvq.robot.curve import unit_pipeline
from bvq.sim.arena import Arena, arena_scenario

#: learning arms: (table sharing, team reward)
ARMS = {"independent": ("independent", False), "shared": ("shared", False),
        "independent-team": ("independent", True), "shared-team": ("shared", True)}
BASELINE = "classical_bv"
LEARNED = "learned"


def training_spec(arm: str, scenario: str, robots: int, episodes: int, seed: int, robot: dict) -> dict:
    sharing, team = ARMS[arm]
    return {"kind": "arena_training", "variant": DEFAULT_VARIANT, "scenario": scenario, "robots": int(robots),
            "episodes": int(episodes), "seed": int(seed), "sharing": sharing, "shared_reward": team,
            "robot": robot}


def trial_spec(controller: str, scenario: str, robots: int, seed: int, layout_seed: int, policy: str | None,
               robot: dict) -> dict:
    """``controller``: :data:`BASELINE` (N classical BVs) or :data:`LEARNED` (the tables of the
    training ``policy`` names, int8 as the boards run them)."""
    return {"kind": "arena_trial", "controller": controller, "scenario": scenario, "robots": int(robots),
            "seed": int(seed), "layout_seed": int(layout_seed), "policy": policy, "robot": robot}


def run_training(spec: dict) -> dict:
    variant = get_variant(spec["variant"])
    robot = from_dict(spec["robot"])
    pipe = variant.pipeline(robot.board.name)
    cfg, arena_spec = arena_scenario(spec["scenario"], spec["robots"])
    arena = Arena(cfg, arena_spec, [robot], [pipe] * spec["robots"])
    tcfg = dataclasses.replace(TrainConfig(**variant.train), episodes=spec["episodes"])
    res = train_arena(arena, tcfg, spec["seed"], spec["sharing"], spec["shared_reward"])
    log = "episode,reward,goals,robot_contacts,other_contacts,ticks\n" + "".join(
        ",".join(str(v) for v in row) + "\n" for row in res.log)
    return {"policy": json.dumps({"variant": variant.name, "tables": res.tables}), "log": log}


def run_trial(spec: dict, policy_text: str | None = None) -> dict:
    robot = from_dict(spec["robot"])
    n = spec["robots"]
    cfg, arena_spec = arena_scenario(spec["scenario"], n)
    if spec["controller"] == LEARNED:
        learned = json.loads(policy_text)
        pipe = unit_pipeline(get_variant(learned["variant"]).pipeline(robot.board.name), robot)
        tables = learned["tables"]
        ctrls = [QBV(pipe, tables[k % len(tables)], quantized=True) for k in range(n)]
        arena = Arena(cfg, arena_spec, [robot], [pipe] * n)
    else:
        ctrls, arena = controllers_in_arena(spec["controller"], None, cfg, arena_spec, [robot])
    res = run_arena_episode(arena, ctrls, spec["seed"], spec["layout_seed"])
    return {"metrics": {"success": [bool(r.success) for r in res], "robot_contacts": [r.robot_contacts for r in res],
                        "wall_contacts": [r.wall_contacts for r in res], "steps": max(r.steps for r in res)}}
