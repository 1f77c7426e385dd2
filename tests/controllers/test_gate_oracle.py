"""experiments/gate_oracle.py (docs/training.md, "What a gate could do with foresight")."""

import subprocess
import sys

import pytest
import scripts

SCRIPT = scripts.EXPERIMENTS / "gate_oracle.py"


def test_the_replay_is_exact_so_an_oracle_without_an_alternative_is_the_bv():
    """Its windows are replays from the start: with the BV as the alternative nothing can differ,
    and the episode it ends with is the BV's own, contact for contact."""
    from bvq.controllers.classical_bv import ClassicalBV
    from bvq.controllers.episode import run_episode

    go = scripts.load("gate_oracle")
    for seed in (go.VALIDATION[0], go.VALIDATION[2]):
        success, contacts, taken, n, log = go.oracle_episode((seed, "none", 50, 100, 0.1, False))
        bv = run_episode(go.World(go.ENTRY_CFG, robot=go.ENTRY_ROBOT), ClassicalBV(), seed=seed, layout_seed=seed)
        assert (success, contacts, taken) == (bv.success, bv.collisions, 0)
        assert n == len(log) == -(-bv.steps // go.TICKS)  # a decision every 10 ticks until the end
        assert all(saved == 0 and ok for _, _, saved, ok in log)


def test_features_put_the_goal_side_first():
    go = scripts.load("gate_oracle")

    class S:
        def __init__(self, left, right, bearing):
            self.mm_left, self.mm_right, self.bearing = left, right, bearing

    mem = go.Memory()
    mem.reset()
    mem.state(S(300, 700, 8192))  # near on the left sets the left counter
    hist = [(300, 700, 0.2, False)] * 10
    f = dict(zip(go.FEATURES, go.features(S(300, 700, 8192), mem, hist)))  # goal 45 deg left
    assert (f["goal-side mm"], f["other-side mm"], f["goal-side memory"], f["other-side memory"]) == (300, 700, 50, 0)
    assert f["turn to goal 0.2 s"] > 0 and abs(f["bearing deg"] - 45.0) < 1e-9
    g = dict(zip(go.FEATURES, go.features(S(300, 700, 65536 - 8192), mem, hist)))  # goal 45 deg right
    assert (g["goal-side mm"], g["goal-side memory"], g["turn to goal 0.2 s"]) == (700, 0, -f["turn to goal 0.2 s"])


def test_script_runs_and_prints_every_row():
    out = subprocess.run([sys.executable, str(SCRIPT), "--layouts", "2", "--alt", "none", "gate", "--jobs", "1",
                          "--horizon", "50"], capture_output=True, text=True, check=True, timeout=300).stdout
    rows = [line.split(" | ") for line in out.splitlines()[1:]]
    assert [r[0] for r in rows] == ["classical BV", "oracle, none", "oracle, gate"]
    assert rows[1][1:3] == rows[0][1:3] and rows[1][3].startswith("0/")


def test_true_ranges_measure_the_body_clearance_goal_side_first():
    """--true-ranges' geometry: 0.5 m from the arena's left wall, facing along it, the body
    (radius 9 cm) clears it by 0.41 m at 90 deg and 0.5 / cos 45 - 0.09 at 45 and 135 deg."""
    import math

    from bvq.sim.config import apply_overrides

    go = scripts.load("gate_oracle")
    w = go.World(apply_overrides(go.ENTRY_CFG, {"maze": {"density": 0.0}}), robot=go.ENTRY_ROBOT)
    w.reset(0, 0)
    w.place(0.5, 2.0, math.pi / 2)

    class S:
        def __init__(self, bearing):
            self.bearing = bearing

    diag = 0.5 / math.cos(math.pi / 4) - 0.09
    free = 1.0 - 0.09  # nothing within the 1 m probe
    left = go.true_ranges(w, S(8192))  # the goal to the left: the wall is on the goal side
    assert left == pytest.approx((diag, free, 0.41, free, diag, free, 0.41, 90.0))
    right = go.true_ranges(w, S(65536 - 8192))
    assert right == pytest.approx((free, diag, free, 0.41, free, diag, 0.41, -90.0))


def test_the_rule_search_and_the_held_out_model_find_a_signal_when_there_is_one():
    """The negative result means something only if the analysis can see a positive one: here
    switching helps exactly when the first feature exceeds 1 and hurts at random elsewhere."""
    import numpy as np

    go = scripts.load("gate_oracle")
    rng = np.random.default_rng(0)
    logs = []
    for _ in range(40):
        log = []
        for _ in range(100):
            f = tuple(rng.normal(size=len(go.FEATURES)))
            saved = 1 if f[0] > 1.0 else -int(rng.random() < 0.3)
            log.append((0, f, saved, True))
        logs.append(log)
    (net, n, helped, hurt), rule, _ = go.rules(logs)[0]
    assert rule[0][:2] == (0, False) and 0.7 < rule[0][2] < 1.3  # "feature 0 > about 1"
    assert helped > 0.8 * n and hurt < 0.1 * n and net > 0.7 * n
    for model, k, net, helped, hurt in go.held_out(logs):
        if k <= 200:  # about 16 % of the other half's 2,000 decisions help
            assert net > 0.8 * k and hurt < 0.1 * k, (model, k, net)
