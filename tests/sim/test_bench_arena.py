"""benchmarks/bench_arena.py runs and prints the 8-robot / 1-robot ratio it measured in one run."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_arena.py"


def test_the_benchmark_prints_both_rates_and_their_ratio():
    out = subprocess.run([sys.executable, str(BENCH), "--steps", "3000", "--repeat", "1", "--robots", "3",
                          "--scenario", "swap"], capture_output=True, text=True, check=True, timeout=300).stdout
    rates = [float(r.replace(",", "")) for r in re.findall(r"in one arena: +([\d,]+) robot-steps/s", out)]
    ratio = float(re.search(r"ratio 3 robots / 1 robot: ([\d.]+)", out).group(1))
    assert len(rates) == 2 and min(rates) > 0 and abs(ratio - rates[1] / rates[0]) < 0.01
