"""Runs a geometry, an online, an envelope or a multi-robot study: its jobs through the experiment's cached runner, then its
report. Kept apart from the study modules so that their reports can import them."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from bvq.experiments import (adapt, adapt_report, envelope, envelope_report, geometry, geometry_report, multi,
                             multi_report)
from bvq.experiments import spread, spread_report
from bvq.experiments.runner import Cache, run_all

Progress = Callable[[int, int], None] | None


def check(plan) -> None:
    """What can fail before a run creates its folder (a robot that cannot be built)."""
    _module(plan).check(plan)


def _module(plan):
    """The study module of a plan."""
    return next(m for m in (spread, geometry, adapt, envelope, multi) if isinstance(plan, m.Study))


def run_study(plan, out, executor, on_progress: Progress, command: str) -> dict:
    """The study ``plan`` is on ``executor``, its outputs into ``out``; returns the run counts."""
    run = {spread: run_spread, geometry: run_geometry, adapt: run_online, envelope: run_envelope, multi: run_multi}[_module(plan)]
    return run(plan, Path(out), executor, on_progress, command)


def run_envelope(s: envelope.Study, out: Path, executor, on_progress: Progress, command: str) -> dict:
    """Every robot's fit (progress in robots), then the outputs."""
    out.mkdir(parents=True, exist_ok=True)
    fits = envelope.run(s, out, executor, on_progress)
    envelope_report.write(s, fits, out, command)
    ran, cached = sum(f.ran for _, f in fits), sum(f.cached for _, f in fits)
    return {"ran": ran, "cached": cached, "jobs": ran + cached}


def run_multi(s: multi.Study, out: Path, executor, on_progress: Progress, command: str) -> dict:
    """Every arm's trainings and every arena trial through the cache; then the outputs."""
    j = multi.jobs(s)
    out.mkdir(parents=True, exist_ok=True)
    results, trained, st = run_all(j.trainings, [x for v in j.trials.values() for x in v], Cache(out / "cache"),
                                   executor, on_progress)
    multi_report.write(s, j, results, trained, out, command)
    return {"ran": st.ran, "cached": st.cached, "jobs": sum(map(len, j.trials.values())) + len(j.trainings)}


def run_spread(s: spread.Study, out: Path, executor, on_progress: Progress, command: str) -> dict:
    """The BV's tuning, the trainings and trials, the online learning (three stages); then the outputs."""
    out.mkdir(parents=True, exist_ok=True)
    j, results, counts = spread.run(s, out, executor, on_progress)
    spread_report.write(s, j, results, out, command)
    return counts


def run_online(s: adapt.Study, out: Path, executor, on_progress: Progress, command: str) -> dict:
    j = adapt.jobs(s)
    out.mkdir(parents=True, exist_ok=True)
    results, trained, st = run_all(j.trainings, [x for v in j.arms.values() for x in v], Cache(out / "cache"),
                                   executor, on_progress, j.texts)
    adapt_report.write(s, j, results, trained, out, command)
    return {"ran": st.ran, "cached": st.cached, "jobs": sum(map(len, j.arms.values())) + len(j.trainings)}


def run_geometry(s: geometry.Study, out: Path, executor, on_progress: Progress, command: str) -> dict:
    """Both stages through the experiment cache in ``out/cache``; then the outputs."""
    geos = geometry.geometries(s)
    st = geometry.stage1(s, geos)
    out.mkdir(parents=True, exist_ok=True)
    cache = Cache(out / "cache")
    n1 = sum(map(len, st.gain_specs.values())) + sum(map(len, st.table_specs.values())) + len(st.trainings)
    per = (2 + len(s.variants))
    total = n1 + per * (s.trials + (len(geos) - 1) * (min(s.trials, s.screen_trials) or s.trials))

    def progress(base: int):
        return None if on_progress is None else (lambda done, _: on_progress(base + done, total))

    r1, trained, c1 = run_all(st.trainings, [x for v in (*st.gain_specs.values(), *st.table_specs.values())
                                             for x in v], cache, executor, progress(0))
    ch = geometry.pick(s, geos, st, r1)
    rec = geometry.recommend(s, geos, ch)
    test = geometry.stage2(s, geos, st, ch, rec[0])
    texts = {pid: res["policy"] for pid, res in trained.items()}
    r2, _, c2 = run_all({}, [x for v in test.values() for x in v], cache, executor, progress(n1), texts)
    geometry_report.write(s, geos, st, ch, test, r2, texts, rec, out, command)
    return {"ran": c1.ran + c2.ran, "cached": c1.cached + c2.cached, "jobs": total}
