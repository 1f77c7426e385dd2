"""A policy file with a seeded random Q-table, for exercising the firmware tool chain.

It decides nothing useful (no training went in) and says so in its ``variant`` and
``training`` fields. Table sizes, footprint and latency depend on the pipeline, not on what
the table has learned, so it stands in for a trained policy when measuring the firmware::

    python -m bvq.verify.random_policy -o /tmp/random.json --seed 1
"""

from __future__ import annotations

import argparse
import random
import sys

from bvq import atomic
from bvq.errors import BvqError
from bvq.pipeline.actions import ACTION_SETS, Reflex, get_action_set
from bvq.pipeline.encoders import ENCODERS
from bvq.pipeline.policy import Policy, save


def make(encoder: str = "paper", actions: str = "paper", reflex: Reflex | None = None, seed: int = 0) -> Policy:
    rng = random.Random(seed)
    n_a = len(get_action_set(actions).actions)
    q = [[rng.uniform(-5.0, 5.0) for _ in range(n_a)] for _ in range(ENCODERS[encoder].n_states)]
    return Policy(q=q, encoder=encoder, actions=actions, reflex=reflex, variant="random-untrained",
                  training={"note": "seeded random Q-table, not trained", "seed": seed})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--out", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--encoder", default="paper", choices=sorted(ENCODERS))
    ap.add_argument("--actions", default="paper", choices=sorted(ACTION_SETS))
    ap.add_argument("--reflex", nargs=2, metavar=("GAIN", "RANGE_MM"))
    a = ap.parse_args()
    try:
        rf = Reflex(float(a.reflex[0]), int(a.reflex[1])) if a.reflex else None
        atomic.check_outputs({"-o": a.out})
        save(make(a.encoder, a.actions, rf, a.seed), a.out)
    except ValueError:
        sys.exit("bvq: error: --reflex takes a gain and a whole number of mm")
    except BvqError as e:
        sys.exit(f"bvq: error: {e}")
    print(f"wrote {a.out} (random, untrained)")


if __name__ == "__main__":
    main()
