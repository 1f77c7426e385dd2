"""A short training run on the static scenario beats the untrained table on unseen layouts.

Set-up (measured; docs/training.md, "Tests that catch a broken learner"): ``hybrid-veer``'s
pipeline (the classical BV's reflex under a learned drive) trained through ``bvq train``'s own
path, but deciding every 25 ticks (0.5 s) with progress shaping of 10 per metre, so that 150
episodes (about 2 s) are enough to learn which way to veer. Its zero table only drives forward on
the reflex and reaches the goal in 13 of the 50 unseen layouts below (26 %); trained with seeds
0-9, the greedy table reached 92-100 % of them (seed 0: 92 %). An update that does not learn
(alpha = 0 leaves exactly the zero table) cannot reach the margin. The shaping gives each
decision its own signal, so a flipped or missing bootstrap still learns to veer here (94-100 %):
those are caught by the convergence check in tests/learn/test_learners.py.
"""

from __future__ import annotations

import dataclasses

from bvq.controllers.qbv import QBV
from bvq.experiments.evaluate import run_trials
from bvq.learn import qlearn
from bvq.learn.learners import FLOAT
from bvq.learn.train import prepare
from bvq.sim.world import World

EPISODES, SEED, TRIALS = 150, 0, 50
TICKS = 25
MARGIN = 0.5  #: the trained table's success rate must exceed the zero table's by this much


def test_short_training_beats_the_zero_table_on_unseen_layouts():
    variant, cfg, tcfg, pipe, worlds = prepare("static", EPISODES, SEED, "hybrid-veer", None)
    tcfg = dataclasses.replace(tcfg, decision_ticks=TICKS, shaping=10.0)
    result = qlearn.train(worlds, pipe, tcfg, SEED)
    tables = {"trained": result.q, "zero": FLOAT.zeros(pipe.n_states, pipe.n_actions)}
    held = dataclasses.replace(pipe, decision_ticks=TICKS)
    controllers = [QBV(held, q, name=name) for name, q in tables.items()]
    runs = run_trials(World(cfg, pipeline=pipe), controllers, eval_seed=0, trials=TRIALS)
    rate = {name: sum(r.success for r in runs[name]) / TRIALS for name in tables}
    assert rate["zero"] <= 0.5, rate  # learning has to matter here for the test to mean anything
    assert rate["trained"] >= rate["zero"] + MARGIN, rate
