"""Helpers shared by test files in several folders of the tree (a test file imports no other)."""

from __future__ import annotations

import random
import subprocess
import sys
import time
from concurrent.futures import Future

from bvq.pipeline import policy as pf
from bvq.pipeline.actions import ACTION_SETS, Reflex
from bvq.pipeline.encoders import ENCODERS
from bvq.verify.random_policy import make as make_random_policy


def one_line_error(result) -> str:
    """The single ``bvq: error:`` line of a refused CLI run (exit 2, no traceback)."""
    assert result.exit_code == 2, (result.exit_code, result.output, result.stderr)
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("bvq: error: ")
    assert "Traceback" not in result.output + result.stderr
    return lines[0]


def start_emulator(args, wait_s: float = 120):
    """``bvq emulate ARGS`` as a user runs it, in its own process: (the process, the port it printed).
    An emulator that ends, or prints no port within ``wait_s`` (its build included), fails the test
    with its stderr."""
    proc = subprocess.Popen([sys.executable, "-m", "bvq", "emulate", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if line.startswith("port "):
            return proc, line.split()[1]
        if not line and proc.poll() is not None:
            break
    proc.kill()
    raise AssertionError(f"bvq emulate printed no port: {proc.stderr.read()[-2000:]}")


def policy_at_tick(tmp_path, dt_s: float):
    """The shipped table, relabelled as trained at another control tick."""
    from bvq.pipeline.defaults import DEFAULT_POLICY

    p = pf.load(DEFAULT_POLICY)
    p.config = dict(p.config, sim=dict(p.config["sim"], dt_s=dt_s))
    path = tmp_path / "tick.json"
    pf.save(p, path)
    return path


#: the smallest paper plan that still runs every section
TINY = """
trials = 2
controllers = ["classical_bv", "qbv_float", "qbv_int8", "wall_follow", "astar", "potential_fields", "dwa"]
[training]
episodes = 12
replicates = 3
[noise_sweep]
levels_pct = [0.0, 10.0]
controllers = ["classical_bv", "qbv_int8"]
[generalization]
unseen_layouts = 2
trials_per_layout = 2
seen_trials = 2
[figures]
dynamic_trials = [0]
corridor_trials = [1]
"""


class InlineExecutor:
    """A concurrent.futures-style executor that runs each job at submit time (and counts them)."""

    def __init__(self):
        self.submitted = 0

    def submit(self, fn, *args):
        self.submitted += 1
        f = Future()
        try:
            f.set_result(fn(*args))
        except BaseException as e:  # pragma: no cover
            f.set_exception(e)
        return f


def frame_values(seq: int, rng: random.Random) -> dict[str, int]:
    """One plausible TELEMETRY frame's fields, drawn from ``rng``."""
    adc_l, adc_r = rng.randint(60, 700), rng.randint(60, 700)
    return {
        "seq": seq & 0xFFFF, "time_ms": 20 * seq, "adc_l": adc_l, "adc_r": adc_r, "enc_l": (5 * seq) & 0xFFFF,
        "enc_r": (5 * seq + 3) & 0xFFFF, "bearing": rng.randrange(65536), "x_mm": min(32767, seq), "y_mm": -7,
        "heading": (seq * 40) & 0xFFFF, "mm_l": 80000 // adc_l, "mm_r": 80000 // adc_r, "state": rng.randrange(40),
        "action": rng.choice([0, 0, 0, 1, 2, 3]), "mem_l": rng.choice([0, 50, 49]), "mem_r": 0, "pwm_l": 204,
        "pwm_r": 204, "decide_cycles": rng.randint(300, 400), "rx_errors": 0, "flags": rng.choice([0, 0, 0, 1]),
    }


#: every encoder x action set x (no reflex, a reflex); a goal bias needs a reflex (it fades over
#: its range), so the gate without one is left out (test_pipeline checks that it is refused)
VARIANTS = [(e, a, r) for e in ENCODERS for a in ACTION_SETS for r in (None, Reflex(2.0, 300))
            if r is not None or not any(x.goal for x in ACTION_SETS[a].actions)]

#: one pipeline per C product of the reflex (bvq.codegen.core.reflex_mul) and proximity
#: width, with the product each target gets; Reflex(2.0, 300) (Mega u8 with a byte-wide
#: proximity, STM32 u32) is in VARIANTS above
REFLEX_PATHS = [
    (("wide-contact", "veer", Reflex(3.0, 600)), "u8", "u32"),  # Mega: 16-bit proximity
    (("paper", "veer", Reflex(0.5, 600)), "u8", "u8"),  # 16-bit proximity on both
    (("paper", "paper", Reflex(0.5, 300)), "u8", "u8"),  # byte proximity on both
    (("wide", "veer", Reflex(4.0, 250)), "u16", "u32"),  # gain > 255 but gain * range fits
    (("wide", "veer", Reflex(6.0, 300)), "u8x2", "u32"),  # gain > 255, gain * range over 16 bits
    (("wide", "gate-b0.8-g0.35", Reflex(6.0, 300)), "u8x2", "u32"),  # ... and a goal bias past PWM_MAX: both clamps
    (("paper", "spin-reverse", Reflex(-1.0, 300)), "s32", "s32"),
]


def random_policy(encoder="paper", actions="paper", reflex=None, seed=0):
    """verify's seeded random table, with a float tie in state 0 (the lowest index must win in C too)."""
    p = make_random_policy(encoder, actions, reflex, seed)
    p.q[0] = [1.0] * len(p.q[0])
    return p
