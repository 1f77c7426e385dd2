"""``bvq train`` without ``--variant``: a controller for the robot of ``--robot`` (docs/robot.md,
"Your own robot"): the BV tuned for it, the memory gate trained over it from several seeds, the
better of the two on validation layouts written as the policy, and a table on unseen layouts."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import click

from bvq import atomic
from bvq.cli.options import progress
from bvq.errors import BvqError
from bvq.experiments.experiment import open_executor
from bvq.experiments.fit import TEST_SEED, VALIDATION_SEED, Fit, FitPlan, fit
from bvq.experiments.runner import Cache
from bvq.learn import curves, trainlog
from bvq.learn.qlearn import TrainConfig
from bvq.pipeline import policy as pf

#: the curves' moving window, as a --variant run draws them
WINDOW = TrainConfig(episodes=1).window


def cache_folder(output: str) -> Path:
    """Where a fit keeps its finished jobs (an interrupted run resumes from there)."""
    out = Path(output)
    return out.with_name(out.name + ".cache")


def run_fit(robot, plan: FitPlan, seed: int, output: str, log_path, plot_path, where: dict) -> None:
    """Fit, then write the policy (with the fit's record), its log and curves, all or none."""
    folder = cache_folder(output)
    try:
        folder.mkdir(exist_ok=True)
    except OSError as e:
        raise BvqError(f"{output}: cannot write its cache folder {folder} ({e.strerror})") from None
    cache = Cache(folder)
    with progress("fitting") as bar:
        tasks: dict[str, int] = {}

        def on_stage(stage, done, total):
            if stage not in tasks:
                tasks[stage] = bar.add_task(stage, total=total, info=stage)
            bar.update(tasks[stage], completed=done, total=total)

        with open_executor(None, where["workers"], where["scheduler"], where["scheduler_timeout"]) as ex:
            result = fit(robot, plan, seed, cache, ex, on_stage)
    policy = result.policy
    policy.training = {**policy.training, "fit": record(result, plan, seed)}
    files: dict = {output: pf.dumps(policy)}
    log = result.log
    if log_path:
        files[log_path] = log
    if plot_path:
        title = (f"bvq train --seed {seed}: the chosen seed's {plan.variant}" if result.learned else
                 f"bvq train --seed {seed}: {plan.variant} seed {seed * 1000}, not exported (the tuned BV is)")
        files[plot_path] = curves.render_png(trainlog.from_csv(log), title, WINDOW, None)
    atomic.write_all(files)
    click.echo(report(result, plan))
    written = [output] + [p for p in (log_path, plot_path) if p and p in files]
    click.echo(f"wrote {', '.join(map(str, written))} (finished jobs kept in {cache_folder(output)})")


def record(result: Fit, plan: FitPlan, seed: int) -> dict:
    """What the policy file keeps of the fit: the gains, the plan, every candidate and the test."""
    return {"seed": seed, "plan": plan_record(plan), "gains": asdict(result.gains), "learned": result.learned,
            "validation_seed": VALIDATION_SEED, "test_seed": TEST_SEED,
            "validation": [r.summary() for r in result.validation], "test": [r.summary() for r in result.test]}


def plan_record(plan: FitPlan) -> dict:
    """The plan as the record keeps it: ``train_scenario`` only when given, so a fit from before it
    existed records what the same fit records now."""
    rec = asdict(plan)
    if rec["train_scenario"] is None:
        del rec["train_scenario"]
    return rec


def report(result: Fit, plan: FitPlan) -> str:
    """The end-of-run table: the exported controller, the tuned BV and the shipped BV."""
    g = result.gains
    lines = [f"BV gains for this robot: base {g.base:g}, inhibition {g.k_inh:g}, goal bias {g.k_goal:g}, "
             f"range {g.range_mm} mm (tuned on {plan.tune_trials} validation layouts)"]
    val = ", ".join(f"{r.name} {100 * r.rate:.0f}% / {sum(r.contacts) / r.trials:.2f}" for r in result.validation)
    lines.append(f"chosen on {plan.select_trials} more validation layouts (success / contacts): {val}")
    trained = len(result.validation) - 1
    if plan.train_scenario:
        lines.append(f"the gates trained in the {plan.train_scenario} scenario, the gains tuned and the export "
                     f"chosen and tested in {plan.scenario}")
    lines.append(f"the learned gate is exported: it beat the tuned BV on validation ({trained} of {plan.seeds} seeds "
                 "trained)" if result.learned else
                 f"the tuned BV is exported (a zero table): none of {trained} trained gates beat it on validation")
    lines.append(f"on {plan.test_trials} unseen layouts (eval seed {TEST_SEED}), the board's odometry, 95% CIs:")
    lines.append(f"  {'controller':<12} {'success':>24} {'contacts/episode':>26} {'stops outside':>14}")
    for r in result.test:
        s = r.summary()
        lines.append(f"  {r.name:<12} {100 * s['success']:6.1f}% [{100 * s['success_ci'][0]:5.1f}, "
                     f"{100 * s['success_ci'][1]:5.1f}] {s['contacts']:12.2f} [{s['contacts_ci'][0]:5.2f}, "
                     f"{s['contacts_ci'][1]:5.2f}] {100 * s['stopped_out']:13.1f}%")
    return "\n".join(lines)
