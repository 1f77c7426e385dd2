"""experiments/bv_gains.py (the classical BV's gain search): it runs, ranks, and refuses evaluation layouts."""

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "experiments" / "bv_gains.py"


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=300)


def test_every_gain_set_ranked_by_success_then_contacts():
    out = _run("--layouts", "2", "--jobs", "1")
    assert out.returncode == 0, out.stderr
    rows = [line.split(" | ") for line in out.stdout.splitlines()[1:]]
    assert len(rows) == 3 * 3 * 3 * 2
    assert sum(r[-1].endswith("*") for r in rows) == 1  # the shipped gains, once
    keys = [(-int(r[4].split("/")[0]), float(r[5])) for r in rows]
    assert keys == sorted(keys)
    assert len(set(keys)) > 1  # the gains do change what happens


def test_evaluation_layouts_are_refused():
    out = _run("--first", str(1 << 30))
    assert out.returncode == 2
    assert "training range" in out.stderr.strip().splitlines()[-1]
