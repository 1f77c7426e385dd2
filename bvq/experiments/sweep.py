"""Train and evaluate many variants, writing the markdown table of ``docs/training.md``.

    python -m bvq.experiments.sweep --episodes 5000 --seed 0 --trials 100 --out runs/ [--jobs 2] \
        [--figure docs/training_curves.png] [VARIANT ...]

For each variant this does exactly what these two commands do (same functions, same bytes)::

    bvq train --scenario static --episodes 5000 --seed 0 --variant V -o runs/V.json --log runs/V.csv --no-plot
    bvq evaluate --policy runs/V.json --scenario static --trials 100 --seed 0 [--quantized] --json runs/V[.int8].eval.json

and then prints one table row per variant: the float and the int8 table against the classical
BV on the same 100 unseen layouts. Wall times go to ``runs/V.time`` (never into the policy).
A variant whose ``runs/V.eval.json`` holds the same run (episodes, seed, trials) is not run again
(an interrupted sweep resumes);
``--figure`` draws every variant's training log into one PNG.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from bvq import atomic
from bvq.errors import BvqError
from bvq.experiments.evaluate import evaluate_policy, load_inputs
from bvq.learn import curves, trainlog
from bvq.learn.train import train_policy
from bvq.learn.variants import VARIANTS, get_variant
from bvq.pipeline import policy as pf
from bvq.stats import format_p


def run_one(name: str, episodes: int, seed: int, trials: int, out: str, scenario: str = "static") -> dict:
    d = Path(out)
    done = d / f"{name}.eval.json"
    run = {"episodes": episodes, "seed": seed, "trials": trials, "scenario": scenario}
    if done.is_file():
        row = json.loads(done.read_text())
        if all(row.get(k) == v for k, v in run.items()):  # the same run, finished earlier
            return row
    d.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    policy, result, _ = train_policy(scenario, episodes, seed, name, None)
    wall = time.perf_counter() - t0
    atomic.write_text(d / f"{name}.json", pf.dumps(policy))
    atomic.write_text(d / f"{name}.csv", trainlog.to_csv(result.log))
    row = {"variant": name, **run, "train_wall_s": round(wall, 1), "train_steps": sum(r.steps for r in result.log),
           "plateau": result.plateau_episode}
    policy, cfg = load_inputs(d / f"{name}.json", scenario, None)
    for quant in (False, True):
        sums, tests = evaluate_policy(policy, cfg, trials, quant, seed)
        q, b = sums
        w = tests["collisions"]
        row["int8" if quant else "float"] = {
            "success": q.success_rate, "success_ci": list(q.success_ci), "collisions": q.collisions[0],
            "path_m": q.path_m[0], "time_s": None if q.time_s is None else q.time_s[0],
            "memory_bytes": q.memory_bytes,
            "bv_success": b.success_rate, "bv_collisions": b.collisions[0], "bv_path_m": b.path_m[0],
            "t": w.t, "df": w.df, "p": w.p,
        }
    atomic.write_text(d / f"{name}.eval.json", json.dumps(row, indent=1, sort_keys=True) + "\n")
    atomic.write_text(d / f"{name}.time", f"{wall:.1f}\n")
    return row


def table(rows: list[dict]) -> str:
    head = ("| variant | table | Q-BV success | Q-BV coll./ep | BV success | BV coll./ep | Welch t (df) | p "
            "| int8 success | int8 coll./ep | int8 p | train wall |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in rows:
        f, q = r["float"], r["int8"]
        lines.append(
            f"| `{r['variant']}` | {r.get('table', '')} | {100 * f['success']:.0f}% | {f['collisions']:.2f} | "
            f"{100 * f['bv_success']:.0f}% | {f['bv_collisions']:.2f} | {f['t']:.2f} ({f['df']:.0f}) | "
            f"{format_p(f['p'])} | {100 * q['success']:.0f}% | {q['collisions']:.2f} | {format_p(q['p'])} | "
            f"{r['train_wall_s']:.0f} s |"
        )
    return head + "\n".join(lines) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=5000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--out", default="runs")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--figure", help="PNG of every variant's training curves")
    ap.add_argument("variants", nargs="*")
    a = ap.parse_args(argv)
    names = a.variants or list(VARIANTS)
    try:
        for n in names:
            get_variant(n)
    except BvqError as e:
        ap.error(str(e))  # one line and exit 2, before any training
    rows = {}
    with ProcessPoolExecutor(a.jobs) as ex:
        futs = {n: ex.submit(run_one, n, a.episodes, a.seed, a.trials, a.out) for n in names}
        for n in names:
            rows[n] = futs[n].result()
            v = get_variant(n)
            p = v.pipeline()
            rows[n]["table"] = f"{p.n_states}x{p.n_actions}"
            print(json.dumps(rows[n]), flush=True)
    print(table([rows[n] for n in names]))
    if a.figure:
        logs = {n: trainlog.from_csv((Path(a.out) / f"{n}.csv").read_text()) for n in names}
        title = f"python -m bvq.experiments.sweep --episodes {a.episodes} --seed {a.seed} (static, training)"
        bold = [n for n in names if get_variant(n).reflex is not None]
        atomic.write_bytes(a.figure, curves.render_comparison(logs, title, bold=bold))


if __name__ == "__main__":
    main()
