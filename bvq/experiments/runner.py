"""Runs trial and training specs on any ``concurrent.futures``-style executor, with a disk cache.

Each finished spec is written atomically to ``<cache>/<kind>/<key[:2]>/<key>.json`` by this
(the parent) process as soon as it completes, so an interrupted run loses only the trials in
flight and the next run picks up the rest. Trials that need a trained policy wait for their
training job and are submitted the moment it finishes; everything else starts at once.
"""

from __future__ import annotations

import json
from concurrent.futures import FIRST_COMPLETED, Future, wait
from pathlib import Path
from typing import Callable, Iterable

from bvq import atomic
from bvq.experiments import trials as tr


class Cache:
    def __init__(self, root: str | Path):
        self.root = Path(root)

    def path(self, key: str, kind: str) -> Path:
        return self.root / kind / key[:2] / f"{key}.json"

    def get(self, key: str, kind: str) -> dict | None:
        p = self.path(key, kind)
        try:
            data = json.loads(p.read_text())
        except (OSError, ValueError):
            return None  # missing or damaged: run it again
        return data.get("result") if data.get("key") == key else None

    def put(self, key: str, kind: str, spec: dict, result: dict) -> None:
        atomic.write_text(self.path(key, kind), json.dumps({"key": key, "spec": spec, "result": result}))


class Stats:
    def __init__(self):
        self.cached = 0
        self.ran = 0


def policy_id(training_key: str) -> str:
    return f"train:{training_key}"


def run_all(trainings: dict[str, dict], trials: Iterable[dict], cache: Cache, executor,
            on_done: Callable[[int, int], None] | None = None,
            policy_texts: dict[str, str] | None = None) -> tuple[dict[str, dict], dict[str, dict], Stats]:
    """Run (or load) every training spec and trial spec.

    ``trainings`` maps a policy id (``"train:<key>"``) to its training spec; a trial spec whose
    ``policy`` is such an id waits for it. ``policy_texts`` supplies policies that need no
    training (``"file:<sha>"`` ids). ``on_done(done, total)`` is called as work completes.
    Returns ``(trial results by key, training results by policy id, stats)``.
    """
    stats = Stats()
    texts: dict[str, str] = dict(policy_texts or {})
    train_out: dict[str, dict] = {}
    results: dict[str, dict] = {}
    unique: dict[str, dict] = {}
    for s in trials:
        unique.setdefault(tr.key_of(s), s)
    total = len(unique) + len(trainings)
    done = 0
    futures: dict[Future, tuple[str, str, dict]] = {}  # future -> (kind, key or id, spec)
    waiting: dict[str, list[tuple[str, dict]]] = {}

    def tick():
        if on_done:
            on_done(done, total)

    for pid, spec in trainings.items():
        k = tr.key_of(spec)
        hit = cache.get(k, "training")
        if hit is not None:
            train_out[pid] = hit
            texts[pid] = hit["policy"]
            done += 1
            stats.cached += 1
        else:
            futures[executor.submit(tr.run, spec)] = ("training", pid, spec)
    for k, spec in unique.items():
        hit = cache.get(k, "trial")
        if hit is not None:
            results[k] = hit
            done += 1
            stats.cached += 1
            continue
        pid = spec.get("policy")
        if pid and pid not in texts:
            if pid not in trainings:
                raise KeyError(f"trial needs policy {pid}, which nothing provides")
            waiting.setdefault(pid, []).append((k, spec))
        else:
            futures[executor.submit(tr.run, spec, texts.get(pid) if pid else None)] = ("trial", k, spec)
    tick()
    try:
        while futures:
            finished, _ = wait(list(futures), return_when=FIRST_COMPLETED)
            for f in finished:
                kind, ident, spec = futures.pop(f)
                res = f.result()
                done += 1
                stats.ran += 1
                if kind == "training":
                    cache.put(tr.key_of(spec), "training", spec, res)
                    train_out[ident] = res
                    texts[ident] = res["policy"]
                    for k, s in waiting.pop(ident, []):
                        futures[executor.submit(tr.run, s, res["policy"])] = ("trial", k, s)
                else:
                    cache.put(ident, "trial", spec, res)
                    results[ident] = res
                tick()
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    return results, train_out, stats
