"""experiments/memory_trials.py (docs/training.md, "A memory bit"): its claims and that it runs."""

import subprocess
import sys

import numpy as np
import scripts

from bvq.controllers.classical_bv import ClassicalBV

SCRIPT = scripts.EXPERIMENTS / "memory_trials.py"


def test_zero_table_is_the_classical_bv():
    """The docstring's claim: learning starts at the baseline (ties go to action 0)."""
    mt = scripts.load("memory_trials")
    zero = mt.GatedBV(np.zeros((mt.N_STATES, 2)), mt.action_gains((1.0, 0.0)), 10, "zero", mt.Memory())
    gated = mt.evaluate(zero, 3, 0)
    bv = mt.evaluate(ClassicalBV(), 3, 0)
    assert [(r.collisions, r.steps, r.path_length_m) for r in gated] == \
        [(r.collisions, r.steps, r.path_length_m) for r in bv]


def test_memory_bit_marks_the_goal_side_only():
    mt = scripts.load("memory_trials")

    class S:  # the two readings and the bearing are all the memory looks at
        def __init__(self, left, right, bearing):
            self.mm_left, self.mm_right, self.bearing = left, right, bearing

    m = mt.Memory()
    m.reset()
    assert m.state(S(300, 800, 8192)) % 2 == 1  # near on the left, goal 45 deg left
    for _ in range(mt.HOLD - 1):
        m.tick()
        assert m.state(S(800, 800, 8192)) % 2 == 1  # remembered for HOLD ticks
    assert m.state(S(800, 800, 65536 - 8192)) % 2 == 0  # the goal on the right: not blocked
    m.tick()
    assert m.state(S(800, 800, 8192)) % 2 == 0  # forgotten


def test_script_runs_and_prints_every_row():
    out = subprocess.run(
        [sys.executable, str(SCRIPT), "--episodes", "2", "--seeds", "0", "--trials", "2", "--eval-seeds", "0", "1",
         "--jobs", "1", "--validate", "3"], capture_output=True, text=True, check=True, timeout=300,
    ).stdout
    rows = [line.split(" | ") for line in out.splitlines()[1:]]
    names = ["classical BV", "hand rule", "learned, seed 0"]
    assert [r[0] for r in rows] == [n for n in names for _ in range(4)]
    assert [(r[1], r[2][-2:]) for r in rows] == [("val", "/3"), ("0", "/2"), ("1", "/2"), ("all", "/4")] * 3
    for i in range(0, len(rows), 4):  # the pooled row is the two evaluation sets together
        assert int(rows[i + 3][2].split("/")[0]) == sum(int(r[2].split("/")[0]) for r in rows[i + 1:i + 3])


def test_validation_layouts_lie_in_the_training_range():
    mt = scripts.load("memory_trials")
    assert 0 <= mt.VALIDATION.start and mt.VALIDATION.stop <= mt.layouts.EVAL_BASE


def test_per_action_options_must_match_the_actions():
    out = subprocess.run([sys.executable, str(SCRIPT), "--gates", "1", "0", "--inh", "1.8"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines()[-1].endswith("--inh needs one value per action (2, as --gates)")


def test_linear_values_share_features_and_tabular_ones_do_not():
    mt = scripts.load("memory_trials")
    f = mt.shared_features()
    assert list(np.diag(f @ f.T)) == [3.0, 6.0] * (mt.N_STATES // 2)  # 1, bin, sector (+ bit and bit x both)
    args = (mt.Memory(), mt.action_gains((1.0, 0.0)), 2, 0, 10, -20.0, 0.01, 0.99)
    tab, lin = mt.train(*args), mt.train(*args, linear=True)
    assert 0 < np.count_nonzero(tab) < np.count_nonzero(lin)
