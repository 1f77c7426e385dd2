"""``bvq render --robots N``: an arena episode, every robot driven by the same kind of controller
(the policy's int8 Q-BV by default), drawn with :mod:`bvq.viz.arena_render`."""

from __future__ import annotations

from bvq.cli.arena_options import arena_world
from bvq.experiments.registry import LABELS, NEEDS_POLICY, controllers_in_arena
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.viz.arena_sources import ArenaRecording, simulate_arena


def record(policy_path, scenario, seed, controller, robot_paths, robots, starts, goals, target,
           max_steps) -> tuple[ArenaRecording, str]:
    """The seeded arena episode, recorded, and what it came to in words."""
    path = resolve_policy(policy_path)
    pol = pf.load(path)
    cfg, spec, profiles = arena_world(pol, str(path), scenario, robots, robot_paths, (target,) if target else (),
                                      max_steps, starts, goals)
    ctrls, arena = controllers_in_arena(controller, pol, cfg, spec, profiles)
    who = LABELS[controller] + (f", policy {pol.variant}" if controller in NEEDS_POLICY else "")
    rec = simulate_arena(ctrls, arena, seed, f"{scenario}, {robots} robots, seed {seed}: {who}")
    end = rec.frames[-1]
    goals_in = sum(w.success for w in arena.worlds)
    return rec, (f"{robots} robots, {goals_in} at their goals, contacts " + " ".join(f"{f.contacts}" for f in end)
                 + f" ({sum(arena.robot_contacts)} robot-robot)")
