"""Turn an experiment :class:`~bvq.experiments.config.Plan` into training and trial specs.

Seeds: trial ``i`` of every scenario uses layout *and* world seed
``layouts.eval_layout(plan.eval_seed, i)``, for every controller: the same layouts, starts,
goals, mover paths and noise draws (paired comparisons), and never a training layout.

Generalization: the paper variant trains on one layout, ``layouts.train_layout(seed)``. "Seen"
trials replay that layout with fresh world seeds (start jitter, sensor timing and noise);
"unseen" trials use ``unseen_layouts`` evaluation layouts, ``trials_per_layout`` each.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from bvq.errors import BvqError
from bvq.experiments import trials as tr
from bvq.experiments.config import Plan
from bvq.experiments.registry import NEEDS_POLICY
from bvq.experiments.runner import policy_id
from bvq.learn import layouts


@dataclass(frozen=True)
class Job:
    tag: tuple  #: where the result goes in the report, e.g. ("main", "static", "astar", 3)
    spec: dict


@dataclass
class Jobs:
    trainings: dict[str, dict]  #: policy id -> training spec
    policy_texts: dict[str, str]  #: policy id -> policy file text (given, not trained)
    policy: str  #: the id every Q-BV trial uses
    jobs: list[Job]
    log_text: str | None  #: the given policy's training log, if any


def build(plan: Plan) -> Jobs:
    t = plan.training
    trainings: dict[str, dict] = {}
    texts: dict[str, str] = {}
    log_text = None
    if t.policy:
        try:
            text = Path(t.policy).read_text()
        except OSError as e:
            raise BvqError(f"experiment config: training.policy: cannot read {t.policy}: {e.strerror}") from None
        from bvq.pipeline.policy import loads

        loads(text, where=t.policy)
        pid = "file:" + hashlib.sha256(text.encode()).hexdigest()
        texts[pid] = text
        if t.log:
            try:
                log_text = Path(t.log).read_text()
            except OSError as e:
                raise BvqError(f"experiment config: training.log: cannot read {t.log}: {e.strerror}") from None
    else:
        spec = tr.training_spec(t.variant, t.scenario, t.episodes, t.seed)
        pid = policy_id(tr.key_of(spec))
        trainings[pid] = spec

    def trial(ctrl: str, sim: dict, seed: int, layout_seed: int, record: bool = False) -> dict:
        return tr.trial_spec(ctrl, sim, seed, layout_seed, pid if ctrl in NEEDS_POLICY else None,
                             plan.target, record)

    jobs: list[Job] = []
    sims = {s: tr.sim_dict(s, {"sensor": {"target": plan.target}}) for s in plan.scenarios}
    for scen in plan.scenarios:
        for ctrl in plan.controllers:
            for i in range(plan.trials):
                s = layouts.eval_layout(plan.eval_seed, i)
                jobs.append(Job(("main", scen, ctrl, i), trial(ctrl, sims[scen], s, s)))
    ns = plan.noise_sweep
    for level in ns.levels_pct:
        sim = tr.sim_dict(ns.scenario, {"sensor": {"target": plan.target, "noise_pct": float(level)}})
        for ctrl in ns.controllers:
            for i in range(plan.sweep_trials):
                s = layouts.eval_layout(plan.eval_seed, i)
                jobs.append(Job(("sweep", float(level), ctrl, i), trial(ctrl, sim, s, s)))
    g = plan.generalization
    gsim = tr.sim_dict(t.scenario, {"sensor": {"target": plan.target}})
    seen = layouts.train_layout(t.seed)
    for ctrl in g.controllers:
        for i in range(g.seen_trials):
            jobs.append(Job(("gen", "seen", ctrl, 0, i), trial(ctrl, gsim, layouts.eval_layout(g.eval_seed, 1000 + i), seen)))
        for k in range(g.unseen_layouts):
            lay = layouts.eval_layout(g.eval_seed, k)
            for i in range(g.trials_per_layout):
                jobs.append(Job(("gen", "unseen", ctrl, k, i),
                                trial(ctrl, gsim, layouts.eval_layout(g.eval_seed, 2000 + k * 1000 + i), lay)))
    f = plan.figures
    if "dynamic" in sims:
        for ctrl in f.dynamic_controllers:
            for i in f.dynamic_trials:
                s = layouts.eval_layout(plan.eval_seed, i)
                jobs.append(Job(("fig2", ctrl, i), trial(ctrl, sims["dynamic"], s, s, record=True)))
    if "corridor" in sims:
        for ctrl in f.corridor_controllers:
            for i in f.corridor_trials:
                s = layouts.eval_layout(plan.eval_seed, i)
                jobs.append(Job(("fig4", ctrl, i), trial(ctrl, sims["corridor"], s, s, record=True)))
    return Jobs(trainings, texts, pid, jobs, log_text)
