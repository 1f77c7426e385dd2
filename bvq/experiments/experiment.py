"""``bvq experiment``'s engine: plan -> jobs -> (cached, parallel) results -> tables, figures, report."""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import Callable

from bvq import atomic
from bvq.experiments import cluster, figures, replicates, report, report_md, studies
from bvq.experiments import plan as planmod
from bvq.experiments import trials as tr
from bvq.experiments.config import Plan
from bvq.experiments.registry import make_controller
from bvq.experiments.runner import Cache, run_all
from bvq.learn import trainlog
from bvq.pipeline.policy import loads

OUTPUTS = ("report.md", "trials.csv", "timing.csv", "summary.csv", "energy.csv", "claims.csv", "failures.csv",
           "table1.csv", "table2.csv", "table2_timing.csv", "noise_sweep.csv", "generalization.csv", "replicates.csv",
           "training_log.csv",
           "fig1_training.png", "fig2_dynamic.png", "fig3_noise.png", "fig4_corridor.png", "policy.json")


def run_experiment(plan: Plan, out: str | Path, executor=None, workers: int | None = None,
                   on_progress: Callable[[int, int], None] | None = None,
                   command: str = "bvq experiment", scheduler: str | None = None,
                   scheduler_timeout: float = 10.0) -> dict:
    """Run (or resume) the plan, write every output into ``out``; returns run counts and time.

    The jobs run on ``executor`` (any ``concurrent.futures``-style one) if given, else on the Dask
    cluster at ``scheduler``, else in a local pool of ``workers`` processes."""
    out = Path(out)
    t0 = time.perf_counter()
    if not isinstance(plan, Plan):  # a geometry or online study
        studies.check(plan)  # a robot that cannot be built fails before the folder exists
        with open_executor(executor, workers, scheduler, scheduler_timeout) as ex:
            info = studies.run_study(plan, out, ex, on_progress, command)
        return {**info, "elapsed_s": time.perf_counter() - t0}
    jobs = planmod.build(plan)  # a bad plan, policy or log fails here, before the folder exists
    with open_executor(executor, workers, scheduler, scheduler_timeout) as ex:  # and a bad cluster here
        out.mkdir(parents=True, exist_ok=True)
        results, trained, stats = run_all(jobs.trainings, (j.spec for j in jobs.jobs), Cache(out / "cache"), ex,
                                          on_progress, jobs.policy_texts)
    elapsed = time.perf_counter() - t0
    policy_text = trained[jobs.policy]["policy"] if jobs.policy in trained else jobs.policy_texts[jobs.policy]
    log_text = trained[jobs.policy]["log"] if jobs.policy in trained else jobs.log_text
    write_outputs(plan, jobs, results, policy_text, log_text, out, elapsed,
                  {"ran": stats.ran, "cached": stats.cached}, command)
    return {"ran": stats.ran, "cached": stats.cached, "elapsed_s": elapsed, "jobs": len(jobs.jobs)}


@contextmanager
def open_executor(given, workers: int | None, scheduler: str | None, timeout: float):
    """The run's executor; one opened here is closed when the run ends, its queued jobs cancelled."""
    if given is not None:
        yield given
    elif scheduler is not None:
        with cluster.executor(scheduler, timeout) as ex:
            yield ex
    else:
        pool = ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1)
        try:
            yield pool
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def write_outputs(plan, jobs, results, policy_text, log_text, out: Path, elapsed, counts, command) -> None:
    """Every table, figure and the report, written together so that the report and its tables agree."""
    main = [j for j in jobs.jobs if j.tag[0] in ("main", "sweep", "gen")]
    files: dict[str, bytes | str] = _trial_tables(main, results)
    groups = report.group(main, results, tr.key_of)
    rows = _tables(plan, jobs, results, groups, log_text)
    reps = replicates.rows(jobs.jobs, results, tr.key_of)
    if reps:
        rows["replicates.csv"] = (reps, replicates.HEADER)
    files.update({name: report.csv_text(r, header) for name, (r, header) in rows.items()})
    files["policy.json"] = policy_text
    if log_text:
        files["training_log.csv"] = log_text
    files.update(_figures(plan, jobs, results, log_text, rows["noise_sweep.csv"][0], command))
    policy = loads(policy_text)
    knows = {c: make_controller(c, policy, jobs.robot).knows for c in plan.controllers}
    t = {name: r for name, (r, _) in rows.items()}
    files["report.md"] = report_md.markdown(plan, groups, t["table1.csv"], t["table2.csv"], t["table2_timing.csv"],
                                            t["claims.csv"], t["failures.csv"], t["noise_sweep.csv"],
                                            t["generalization.csv"], knows, elapsed, counts, t["energy.csv"],
                                            replicates.markdown(reps, plan.training.seed))
    atomic.write_all({out / name: data for name, data in files.items()})  # the report and its tables agree
    for name in OUTPUTS:  # an earlier run's figure or log that this plan does not make
        if name not in files:
            (out / name).unlink(missing_ok=True)


def _trial_tables(main: list, results: dict) -> dict[str, str]:
    """trials.csv and timing.csv: one row per trial of the main, sweep and generalization groups."""
    def cols(tag):  # group, condition, controller, layout (generalization only), trial
        return [str(tag[0]), str(tag[1]), str(tag[2]), str(tag[3]) if len(tag) == 5 else "", tag[-1]]

    norm, norm_t = [], []
    for j in main:
        res = results[tr.key_of(j.spec)]
        m = res["metrics"]
        norm.append(cols(j.tag) + [j.spec["seed"], j.spec["layout_seed"], m["success"], m["collisions"],
                                   m["path_length_m"], m["time_s"], m["steps"], m["curvature_var"],
                                   len(m["impact_speeds"]), sum(1 for v in m["impact_speeds"] if v < 0.10),
                                   m["memory_bytes"]])
        norm_t.append(cols(j.tag) + [res["timing"]["decide_us"]])
    tag_cols = ["group", "condition", "controller", "layout", "trial"]
    return {"trials.csv": report.csv_text(norm, tag_cols + ["seed", "layout_seed", "success", "collisions",
                                                            "path_length_m", "time_s", "steps", "curvature_var",
                                                            "contacts", "low_speed_contacts", "memory_bytes"]),
            "timing.csv": report.csv_text(norm_t, tag_cols + ["decide_us"])}


def _tables(plan, jobs, results, groups, log_text) -> dict[str, tuple[list, list[str]]]:
    """file name -> (rows, header) of every summary table."""
    t2, t2t = report.table2_rows(groups, "static" if "static" in plan.scenarios else plan.scenarios[0],
                                 plan.controllers)
    return {"summary.csv": (report.summary_rows(groups, "main"), ["scenario", "controller", "n",
                                                                  *report.SUMMARY_HEADER]),
            "energy.csv": (report.energy_rows(groups), report.ENERGY_HEADER),
            "claims.csv": (report.claim_rows(groups), report.CLAIM_HEADER),
            "failures.csv": (report.failure_rows(groups), report.FAILURE_HEADER),
            "table1.csv": (report.table1_rows(log_text) if log_text else [], report.TABLE1_HEADER),
            "table2.csv": (t2, report.TABLE2_HEADER),
            "table2_timing.csv": (t2t, report.TABLE2_TIMING_HEADER),
            "noise_sweep.csv": (report.sweep_table(groups), report.SWEEP_HEADER),
            "generalization.csv": (report.gen_table(jobs.jobs, results, tr.key_of), report.GEN_HEADER)}


def _figures(plan, jobs, results, log_text, sweep: list, cmd: str) -> dict[str, bytes]:
    """The figures this plan makes: Fig. 1 needs a training log, 2 and 4 their scenarios, 3 a sweep."""
    files = {}
    if log_text:
        log_rows = trainlog.from_csv(log_text)
        files["fig1_training.png"] = figures.training_png(
            log_rows, f"Fig. 1 Q-BV training ({plan.training.variant}, {len(log_rows)} episodes); {cmd}")
    for fig, name, draw in (("fig2", "fig2_dynamic.png", figures.dynamic_png),
                            ("fig4", "fig4_corridor.png", figures.corridor_png)):
        panels: dict[int, dict] = {}
        for j in jobs.jobs:
            if j.tag[0] == fig:
                res = results[tr.key_of(j.spec)]
                tj = dict(res["trajectory"], success=res["metrics"]["success"],
                          collisions=res["metrics"]["collisions"], curvature_var=res["metrics"]["curvature_var"])
                panels.setdefault(j.tag[2], {})[j.tag[1]] = tj
        if panels:
            files[name] = draw(sorted(panels.items()), cmd)
    if sweep:
        files["fig3_noise.png"] = figures.noise_png(sweep, cmd)
    return files
