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
    unique: dict[str, dict] = {}
    for s in trials:
        unique.setdefault(tr.key_of(s), s)
    run = _Run(cache, executor, on_done, dict(policy_texts or {}), len(unique) + len(trainings))
    for pid, spec in trainings.items():
        run.training(pid, spec)
    for k, spec in unique.items():
        run.trial(k, spec, trainings)
    run.tick()
    try:
        while run.futures:
            finished, _ = wait(list(run.futures), return_when=FIRST_COMPLETED)
            for f in finished:
                run.finished(f)
    except BaseException:
        for f in run.futures:
            f.cancel()
        raise
    return run.results, run.train_out, run.stats


class _Run:
    """One :func:`run_all`: what is done, what runs, and which trials wait for which training."""

    def __init__(self, cache: Cache, executor, on_done, texts: dict[str, str], total: int):
        self.cache, self.executor, self.on_done, self.texts, self.total = cache, executor, on_done, texts, total
        self.stats = Stats()
        self.done = 0
        self.train_out: dict[str, dict] = {}
        self.results: dict[str, dict] = {}
        self.futures: dict[Future, tuple[str, str, dict]] = {}  # future -> (kind, key or id, spec)
        self.waiting: dict[str, list[tuple[str, dict]]] = {}

    def tick(self) -> None:
        if self.on_done:
            self.on_done(self.done, self.total)

    def training(self, pid: str, spec: dict) -> None:
        hit = self.cache.get(tr.key_of(spec), "training")
        if hit is None:
            self.futures[self.executor.submit(tr.run, spec)] = ("training", pid, spec)
            return
        self.train_out[pid] = hit
        self.texts[pid] = hit["policy"]
        self.done += 1
        self.stats.cached += 1

    def trial(self, k: str, spec: dict, trainings: dict[str, dict]) -> None:
        hit = self.cache.get(k, "trial")
        if hit is not None:
            self.results[k] = hit
            self.done += 1
            self.stats.cached += 1
            return
        pid = spec.get("policy")
        if pid and pid not in self.texts:
            if pid not in trainings:
                raise KeyError(f"trial needs policy {pid}, which nothing provides")
            self.waiting.setdefault(pid, []).append((k, spec))
        else:
            self.futures[self.executor.submit(tr.run, spec, self.texts.get(pid) if pid else None)] = ("trial", k, spec)

    def finished(self, f: Future) -> None:
        """Cache a finished job; a finished training submits the trials that waited for it."""
        kind, ident, spec = self.futures.pop(f)
        res = f.result()
        self.done += 1
        self.stats.ran += 1
        if kind == "training":
            self.cache.put(tr.key_of(spec), "training", spec, res)
            self.train_out[ident] = res
            self.texts[ident] = res["policy"]
            for k, s in self.waiting.pop(ident, []):
                self.futures[self.executor.submit(tr.run, s, res["policy"])] = ("trial", k, s)
        else:
            self.cache.put(ident, "trial", spec, res)
            self.results[ident] = res
        self.tick()
