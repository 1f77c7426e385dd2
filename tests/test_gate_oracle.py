"""experiments/gate_oracle.py (docs/training.md, "What a gate could do with foresight")."""

import subprocess
import sys

import scripts

SCRIPT = scripts.EXPERIMENTS / "gate_oracle.py"


def test_the_replay_is_exact_so_an_oracle_without_an_alternative_is_the_bv():
    """Its windows are replays from the start: with the BV as the alternative nothing can differ,
    and the episode it ends with is the BV's own, contact for contact."""
    from bvq.controllers.classical_bv import ClassicalBV
    from bvq.controllers.episode import run_episode

    go = scripts.load("gate_oracle")
    for seed in (go.VALIDATION[0], go.VALIDATION[2]):
        success, contacts, taken, n, log = go.oracle_episode((seed, "none", 50, 100, 0.1))
        bv = run_episode(go.World(go.load_config("static")), ClassicalBV(), seed=seed, layout_seed=seed)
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
