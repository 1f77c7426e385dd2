"""One unit of work each: a trial (controller × world × seeds) or a training run.

Specs are plain JSON-able dicts so any ``concurrent.futures`` executor (a process pool here, a
cluster later) can ship them. Each spec has a cache key: the SHA-256 of its canonical JSON,
where the world is given by its fully resolved simulator config, not the scenario's name; so
"static" and "noise sweep at 0 %" are the same trial and run once. Results are JSON too.

Host timing (µs per decision) is returned apart from the metrics (``"timing"``): it is the one
output that differs between two runs of the same spec.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from bvq.boards import target_of
from bvq.controllers.episode import run_episode
from bvq.experiments import arena_trials
from bvq.experiments.registry import controller_in_world
from bvq.learn import trainlog
from bvq.learn.online import adapt, log_csv
from bvq.learn.train import train_policy
from bvq.learn.variants import get_variant, with_bv_gains
from bvq.pipeline.policy import dumps, loads
from bvq.robot import from_dict
from bvq.sim.config import apply_overrides, config_from_dict, config_to_dict, load_config
from bvq.sim.units import FACTORS
from bvq.sim.world import World

CODE_VERSION = 2  #: bump when a change alters trial outcomes, to invalidate old caches (2: single-channel counting)


def canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


def key_of(spec: dict) -> str:
    return hashlib.sha256(canonical({"v": CODE_VERSION, **spec}).encode()).hexdigest()


def sim_dict(scenario: str, overrides: dict | None = None) -> dict:
    """The resolved simulator config of a scenario with TOML-shaped overrides, as a dict."""
    cfg = load_config(scenario)
    if overrides:
        cfg = apply_overrides(cfg, overrides)
    return config_to_dict(cfg)


def trial_spec(controller: str, sim: dict, seed: int, layout_seed: int, policy_sha: str | None,
               robot: dict, record: bool = False, gains: dict | None = None) -> dict:
    """``gains``: the classical BV's, when not its tuned ones (absent from the spec, and so from
    its cache key, when not given: earlier results stay valid)."""
    spec = {
        "kind": "trial",
        "metrics": 2,  #: what a result holds; 2 added the energy fields, so older cached results rerun
        "controller": controller,
        "sim": sim,
        "seed": int(seed),
        "layout_seed": int(layout_seed),
        "policy": policy_sha,
        "robot": robot,
        "record": bool(record),
    }
    if gains is not None:
        spec["gains"] = dict(gains)
    return spec


def training_spec(variant: str, scenario: str, episodes: int, seed: int, robot: dict,
                  gains: dict | None = None, randomize: int = 0, factors: tuple[str, ...] | None = None) -> dict:
    """``gains``: a gate variant over a BV with these gains (bvq.learn.variants.with_bv_gains);
    ``randomize``: over that many units of the spread's training range, varying ``factors`` (all
    when None); each absent from the spec when not given, so earlier cached trainings stay valid."""
    spec = {"kind": "training", "variant": variant, "scenario": scenario, "episodes": int(episodes),
            "seed": int(seed), "robot": robot}
    if gains is not None:
        spec["gains"] = dict(gains)
    if randomize:
        spec["randomize"] = int(randomize)
        if factors is not None:
            spec["randomize_factors"] = list(factors)
    return spec


def online_spec(policy_text: str, sim: dict, robot: dict, episodes: int, seed: int, learn: dict) -> dict:
    """The board's learner learning on from ``policy_text``'s exported table (:mod:`bvq.learn.online`)."""
    return {"kind": "online", "policy_text": policy_text, "sim": sim, "robot": robot, "episodes": int(episodes),
            "seed": int(seed), "learn": dict(learn)}


# --------------------------------------------------------------------------- workers

_POLICIES: dict[str, Any] = {}  #: per-process cache: policy sha -> Policy


def _policy(sha: str, text: str | None):
    if sha not in _POLICIES:
        _POLICIES[sha] = loads(text, where=f"policy {sha[:12]}")
    return _POLICIES[sha]


class _Recorder:
    """Wraps a controller to record the movers each tick (for the trajectory figures)."""

    def __init__(self, inner):
        self.inner = inner
        self.movers: list = []

    def __getattr__(self, k):
        return getattr(self.inner, k)

    def reset(self, world):
        self.movers = [[(round(m[0], 4), round(m[1], 4), round(m[4], 4)) for m in world.movers]]
        self.inner.reset(world)

    def act(self, world, sensing):
        out = self.inner.act(world, sensing)
        self.movers.append([(round(m[0], 4), round(m[1], 4), round(m[4], 4)) for m in world.movers])
        return out

    def memory_bytes(self):
        return self.inner.memory_bytes()


def run_trial(spec: dict, policy_text: str | None = None) -> dict:
    """Run one trial spec; returns ``{"metrics": ..., "timing": ..., ["trajectory": ...]}``."""
    cfg = config_from_dict(spec["sim"])
    policy = _policy(spec["policy"], policy_text) if spec.get("policy") else None
    ctrl, world = controller_in_world(spec["controller"], policy, cfg, from_dict(spec["robot"]), spec.get("gains"))
    rec = _Recorder(ctrl) if spec["record"] else None
    res = run_episode(world, rec or ctrl, spec["seed"], spec["layout_seed"], record=spec["record"])
    out = {
        "metrics": {
            "success": bool(res.success),
            "collisions": int(res.collisions),
            "path_length_m": round(float(res.path_length_m), 6),
            "time_s": round(float(res.time_s), 6),
            "steps": int(res.steps),
            "curvature_var": round(float(res.curvature_var), 6),
            "impact_speeds": [round(float(v), 6) for v in res.impact_speeds],
            "low_speed_share": round(float(res.low_speed_share), 6),
            "memory_bytes": int(ctrl.memory_bytes()),
            "energy_j": round(float(res.energy_j), 6),
            "peak_power_w": round(float(res.peak_power_w), 6),
            "peak_current_a": round(float(res.peak_current_a), 6),
        },
        "timing": {"decide_us": float(res.decide_us)},
    }
    if spec["record"]:
        lay = world.layout
        out["trajectory"] = {
            "poses": [(round(x, 4), round(y, 4)) for x, y, _ in res.trajectory],
            "movers": rec.movers,
            "rects": [list(r) for r in lay.rects],
            "size": list(lay.size),
            "goal": list(world.goal[:2]),
            "goal_radius": world.robot.goal.radius_mm / 1000.0,
        }
    return out


def run_training(spec: dict) -> dict:
    """Train the Q-BV; returns the policy file text and the per-episode CSV log."""
    variant = get_variant(spec["variant"])
    if "gains" in spec:
        variant = with_bv_gains(variant, **spec["gains"])
    policy, result, _ = train_policy(spec["scenario"], spec["episodes"], spec["seed"], variant,
                                     None, False, robot=from_dict(spec["robot"]), randomize=spec.get("randomize", 0),
                                     factors=tuple(spec.get("randomize_factors", FACTORS)))
    return {"policy": dumps(policy), "log": trainlog.to_csv(result.log)}


def run_online(spec: dict) -> dict:
    """Learn on the robot of ``spec`` (its sim's reality); returns the learned policy and its log."""
    start = loads(spec["policy_text"], where="online start policy")
    robot = from_dict(spec["robot"])
    world = World(config_from_dict(spec["sim"]), pipeline=start.pipeline(target_of(robot.board.name)), robot=robot)
    kw = dict(spec["learn"])
    zeros = kw.pop("zeros", False)
    policy, stats = adapt(start, world, spec["episodes"], spec["seed"], kw, zeros)
    return {"policy": dumps(policy), "log": log_csv(stats)}


def run(spec: dict, policy_text: str | None = None) -> dict:
    """Executor entry point: dispatch on the spec's kind."""
    if spec["kind"] == "arena_training":
        return arena_trials.run_training(spec)
    if spec["kind"] == "arena_trial":
        return arena_trials.run_trial(spec, policy_text)
    if spec["kind"] == "training":
        return run_training(spec)
    if spec["kind"] == "online":
        return run_online(spec)
    return run_trial(spec, policy_text)
