"""``bvq train``: tabular Q-learning in the simulator, written as a versioned policy file.

Everything is checked before the first episode (variant, scenario, TOML, output paths) and
every output (policy, CSV log, PNG) is rendered in memory first and then written atomically,
so a failure never leaves a half-written file behind.
"""

from __future__ import annotations

from pathlib import Path

import click

from bvq import atomic
from bvq.boards import target_of
from bvq.cli.options import progress, robot_option
from bvq.errors import BvqError
from bvq.learn import layouts
from bvq.learn.online import adapt, log_csv
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import load as load_robot
from bvq.robot import robot_for
from bvq.robot.envelope import outside

#: bvq.sim.units.FACTORS (a test holds them equal; importing it here would load pymunk for --help)
PARTS = ("v80", "span", "motor", "wheel", "track", "mount")


@click.command("train")
@click.option("--scenario", default="static", show_default=True, help="static, dynamic or noisy")
@click.option("--episodes", type=click.IntRange(min=1), default=5000, show_default=True)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("-o", "--output", type=click.Path(dir_okay=False), required=True, help="policy file to write")
@click.option("--variant", default=None, help="train this one variant from --seed (`bvq train --list-variants`); without it, fit the robot (above)")
@click.option("--config", "toml", type=click.Path(dir_okay=False), default=None, help="TOML overrides of the scenario")
@robot_option
@click.option("--log", "log_path", type=click.Path(dir_okay=False), default=None, help="per-episode CSV log")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
              help="training-curve PNG [default: next to the policy, <name>.curves.png]")
@click.option("--no-plot", is_flag=True, help="do not write the PNG")
@click.option("--stop-at-plateau", is_flag=True, help="stop at the detected reward plateau instead of running all episodes")
@click.option("--learner", type=click.Choice(["float", "fixed"]), default="float", show_default=True,
              help="float: train a table from zeros (the paper's Q-learning); fixed: the board's int16 learner "
                   "learning on from --start's exported table, as the robot would (docs/online.md)")
@click.option("--start", "start_path", type=click.Path(dir_okay=False), default=None,
              help="--learner fixed: the policy the board starts from [default: the shipped policy]")
@click.option("--from-zeros", is_flag=True, help="--learner fixed: start from a zero table instead of --start's")
@click.option("--no-trim", is_flag=True, help="--learner fixed: learn no wheel trim (docs/online.md)")
@click.option("--no-floor", is_flag=True, help="--learner fixed: learn no Sharp floors (docs/online.md)")
@click.option("--frozen-table", is_flag=True,
              help="--learner fixed: keep the table as exported, learn the wheel trim and the Sharp floors only")
@click.option("--seeds", type=click.IntRange(1, 64), default=8, show_default=True,
              help="without --variant: training seeds of the memory gate over the tuned BV at most (seed*1000+k)")
@click.option("--round-seeds", type=click.IntRange(0, 64), default=4, show_default=True,
              help="without --variant: seeds trained a round; the fit stops after the first round whose choice is a "
                   "trained table (0: all --seeds at once)")
@click.option("--tune-trials", type=click.IntRange(2, 10_000), default=60, show_default=True,
              help="without --variant: validation layouts the BV's gains are tuned on")
@click.option("--select-trials", type=click.IntRange(2, 10_000), default=300, show_default=True,
              help="without --variant: further validation layouts the exported controller is chosen on")
@click.option("--test-trials", type=click.IntRange(2, 10_000), default=200, show_default=True,
              help="without --variant: unseen layouts of the closing table")
@click.option("-j", "--jobs", type=click.IntRange(1, 256), default=None,
              help="without --variant: worker processes [default: all cores]")
@click.option("--scheduler", metavar="tcp://HOST:PORT", default=None,
              help="without --variant: run the jobs on this Dask cluster instead of local processes")
@click.option("--randomize", type=click.IntRange(0, 200), default=0, show_default=True, metavar="N",
              help="train over N units drawn from the spread's training range (Sharps, motors, wheels, track, "
                   "mounts: docs/simulation.md, \"Unit spread\"), one each episode in turn; 0: the profile's robot")
@click.option("--randomize-parts", "parts", metavar="PART,...", default=None, callback=lambda _c, _p, v: _parts(v),
              help="with --randomize: the parts the units vary, of " + ", ".join(PARTS) + " [default: all]")
@click.option("--train-scenario", metavar="SCENARIO", default=None,
              help="without --variant: the scenario the gates train in, e.g. noisy (5 % reading noise), while "
                   "the gains are tuned and the export chosen and tested in --scenario [default: --scenario]")
@click.option("--list-variants", is_flag=True, is_eager=True, expose_value=False,
              callback=lambda ctx, _p, v: _list_variants(ctx) if v else None, help="list variants and exit")
def command(scenario, episodes, seed, output, variant, toml, robot_path, log_path, plot_path, no_plot, stop_at_plateau,
            learner, start_path, from_zeros, no_trim, no_floor, frozen_table, seeds, round_seeds, tune_trials,
            select_trials, test_trials, jobs, scheduler, randomize, parts, train_scenario):
    """Train a controller for the robot (--robot) and write a versioned policy file.

    Without --variant: tune the classical BV's gains for this robot, train the memory gate over
    that BV from up to --seeds seeds in rounds of --round-seeds, export whichever of the two does
    better on validation layouts, and print both with the shipped BV on unseen layouts. With
    --variant: train that one variant from --seed (the paper's Q-learning and the experiments'
    set-ups)."""
    learns = {"trim": not no_trim, "table": not frozen_table, "floor": not no_floor}
    if randomize and learner == "fixed":
        raise BvqError("--randomize trains a table over drawn units: the board's learner (--learner fixed) "
                       "learns on one robot, leave one of them out")
    if parts is not None and not randomize:
        raise BvqError("--randomize-parts names the parts --randomize N varies: give --randomize too")
    if train_scenario is not None and (variant is not None or learner == "fixed"):
        raise BvqError("--train-scenario is the fit's (no --variant, no --learner fixed): those train in --scenario")
    if _check_learner(learner, variant, stop_at_plateau, start_path, from_zeros or not all(learns.values()), learns):
        return _train_fixed(scenario, episodes, seed, output, toml, robot_path, log_path, start_path, from_zeros,
                            learns)
    if variant is None:
        return _fit(scenario, episodes, seed, output, toml, robot_path, log_path, plot_path, no_plot, stop_at_plateau,
                    dict(seeds=seeds, round_seeds=round_seeds, tune_trials=tune_trials, select_trials=select_trials,
                         test_trials=test_trials, randomize=randomize, parts=parts, train_scenario=train_scenario),
                    {"workers": jobs, "scheduler": scheduler, "scheduler_timeout": 10.0})
    _train_variant(scenario, episodes, seed, output, variant, toml, robot_path, log_path, plot_path, no_plot,
                   stop_at_plateau, randomize, parts)


def _parts(text: str | None) -> tuple[str, ...] | None:
    """``--randomize-parts v80,span`` as a tuple, each name checked (a click error names a bad one)."""
    if text is None:
        return None
    names = tuple(x.strip() for x in text.split(",") if x.strip())
    if not names or (bad := [x for x in names if x not in PARTS]):
        raise click.BadParameter(f"{(bad or [text])[0]!r} is not a part (parts: {', '.join(PARTS)})")
    return names


def _train_variant(scenario, episodes, seed, output, variant, toml, robot_path, log_path, plot_path, no_plot,
                   stop_at_plateau, randomize=0, parts=None) -> None:
    """One named variant from one seed: the policy, its log and its curves, all or none."""
    from bvq.learn import curves, trainlog  # deferred with the rest: pymunk; `bvq --help` loads none of it
    from bvq.learn.train import prepare, train_policy

    if plot_path is None and not no_plot and output:
        plot_path = str(Path(output).with_name(Path(output).stem + ".curves.png"))
    atomic.check_outputs({"-o": output, "--log": log_path, "--plot": plot_path}, {"--config": toml, "--robot": robot_path})
    out = Path(output)
    atomic.check_suffix("--plot", plot_path, ".png")
    robot = load_robot(robot_path)
    prepared = prepare(scenario, episodes, seed, variant, toml, stop_at_plateau, robot, randomize, parts or PARTS)

    with progress("training") as bar:
        task = bar.add_task("train", total=episodes, info="")
        stats = {"succ": 0, "n": 0}

        def on_episode(ep, row):
            stats["n"] += 1
            stats["succ"] += row.success
            if ep % 25 == 24 or ep == episodes - 1:
                bar.update(task, completed=ep + 1,
                           info=f"eps {row.epsilon:.2f} success {100 * stats['succ'] / stats['n']:.0f}%")
                stats["succ"] = stats["n"] = 0

        policy, result, v = train_policy(scenario, episodes, seed, variant, toml, stop_at_plateau, on_episode, prepared,
                                         robot, randomize, parts or PARTS)
        bar.update(task, completed=episodes if not result.stopped_at_plateau else result.episodes_run)

    text = pf.dumps(policy)
    log_text = trainlog.to_csv(result.log) if log_path else None
    png = None
    if plot_path:
        title = (f"bvq train --scenario {scenario} --episodes {episodes} --seed {seed} --variant {v.name}")
        png = curves.render_png(result.log, title, policy.training["train_config"]["window"], result.plateau_episode)
    files: dict = {out: text}
    if log_text is not None:
        files[log_path] = log_text
    if png is not None:
        files[plot_path] = png
    atomic.write_all(files)
    s = result.summary()
    pl = result.plateau_episode
    click.echo(
        f"variant {v.name}: {result.episodes_run} episodes, last {s['last_window']}: success "
        f"{100 * s['success_rate']:.1f}%, collisions {s['collisions_mean']:.2f}/episode, reward "
        f"{s['reward_mean']:.2f}; plateau " + (f"at episode {pl}" if pl is not None else "not reached")
        + (" (stopped there)" if result.stopped_at_plateau else "")
    )
    click.echo(f"wrote {out}" + (f", {log_path}" if log_path else "") + (f", {plot_path}" if png else ""))


def _fit(scenario, episodes, seed, output, toml, robot_path, log_path, plot_path, no_plot, stop_at_plateau, sizes,
         where) -> None:
    """The default: a controller fitted to the robot (bvq.cli.train_fit)."""
    from bvq.cli.train_fit import run_fit  # deferred with the rest: pymunk and scipy
    from bvq.experiments.fit import FitPlan
    from bvq.sim.config import load_config, validate
    from bvq.sim.world import World

    if plot_path is None and not no_plot and output:
        plot_path = str(Path(output).with_name(Path(output).stem + ".curves.png"))
    atomic.check_outputs({"-o": output, "--log": log_path, "--plot": plot_path}, {"--config": toml, "--robot": robot_path})
    atomic.check_suffix("--plot", plot_path, ".png")
    cfg = validate(load_config(scenario, toml))  # a bad file fails as it does for a --variant run
    if sizes["train_scenario"] is not None:
        load_config(sizes["train_scenario"])  # a bad name fails in one line, before any job
    robot = load_robot(robot_path)
    World(cfg, robot=robot).reset(0, layouts.train_layout(seed))  # an impossible maze fails now, in one line
    if toml is not None or stop_at_plateau:
        raise BvqError("--config and --stop-at-plateau train one --variant: the fit tunes and trains in the "
                       "scenario's own world (name --variant memory-gate for a single run)")
    if where["scheduler"] is not None and where["workers"] is not None:
        raise BvqError("--scheduler runs the jobs on the cluster's workers; leave out --jobs (local processes)")
    _warn_outside(robot)
    run_fit(robot, FitPlan(scenario=scenario, episodes=episodes, **sizes), seed, output, log_path,
            None if no_plot else plot_path, where)


def _warn_outside(robot) -> None:
    """A profile outside the envelope trains, with a warning per field (docs/robot.md)."""
    for line in outside(robot):
        click.echo(f"bvq: warning: {line}", err=True)


def _check_learner(learner, variant, stop_at_plateau, start_path, fixed_only: bool, learns: dict) -> bool:
    """Whether this is the fixed learner's run; options that belong to the other learner fail,
    and so does a fixed learner left nothing to learn."""
    if learner == "fixed":
        if variant is not None or stop_at_plateau:
            raise BvqError("--learner fixed learns on --start's table with its variant's pipeline: "
                           "leave out --variant and --stop-at-plateau")
        if not any(learns.values()):
            raise BvqError("--no-trim and --no-floor with --frozen-table leave nothing to learn")
        return True
    if start_path is not None or fixed_only:
        raise BvqError("--start, --from-zeros, --no-trim, --no-floor and --frozen-table are for --learner fixed")
    return False


def _train_fixed(scenario, episodes, seed, output, toml, robot_path, log_path, start_path, from_zeros,
                 learns: dict) -> None:
    """The board's learner in the simulator: a policy file of the table it ends with, and its log."""
    from bvq.sim.config import load_config  # deferred with the rest: pymunk
    from bvq.sim.world import World

    atomic.check_outputs({"-o": output, "--log": log_path}, {"--config": toml, "--robot": robot_path,
                                                             "--start": start_path})
    if start_path == "":
        raise BvqError("--start is empty: give a policy file, or leave the option out for the shipped one")
    start = pf.load(resolve_policy(start_path))
    robot = robot_for(start, robot_path, f"--start {start_path or 'the shipped policy'}")
    cfg = load_config(scenario, toml)
    start.require_tick(cfg.dt_s, f"scenario {scenario}", "give a --config with the policy's tick")
    world = World(cfg, pipeline=start.pipeline(target_of(robot.board.name)), robot=robot)
    recent: list[int] = []
    with progress("learning on the board's learner") as bar:
        task = bar.add_task("learn", total=episodes, info="")

        def on_episode(ep, st):
            recent.append(int(st.success))
            if ep % 10 == 9 or ep == episodes - 1:
                bar.update(task, completed=ep + 1, info=f"success {sum(recent)}/{len(recent)} of the last")
                recent.clear()

        policy, stats = adapt(start, world, episodes, seed, learns, zeros=from_zeros, on_episode=on_episode)
    files: dict = {output: pf.dumps(policy)}
    if log_path:
        files[log_path] = log_csv(stats)
    atomic.write_all(files)
    info = policy.training["online"]
    trim = f", wheel trim {info['trim']['t']:+d}/1024" if "trim" in info else ", no wheel trim"
    if "floor" in info:
        trim += f", Sharp floors {info['floor']['f'][0]}/{info['floor']['f'][1]} (nominal {info['floor']['params']['nominal']})"
    click.echo(f"fixed learner: {episodes} episodes, {info['updates']} updates{trim}, success "
               f"{100 * info['success_rate']:.1f}% while learning; wrote {output}" + (f", {log_path}" if log_path else ""))


def _list_variants(ctx: click.Context) -> None:
    """The recommended variants first, each with what it is for; then the experiments' record."""
    from bvq.learn.variants import DEFAULT_VARIANT, RECOMMENDED, VARIANTS  # deferred: pymunk, via the trainer

    def line(v, use: str = "") -> str:
        p = v.pipeline()
        mark = " (default)" if v.name == DEFAULT_VARIANT else ""
        head = f"{v.name}{mark}: {p.n_states}x{p.n_actions} = {v.table_bytes()} B int8 table."
        return f"{head} For {use}. {v.doc}" if use else f"{head} {v.doc}"

    click.echo("Recommended:")
    for name, use in RECOMMENDED.items():
        click.echo(line(VARIANTS[name], use))
    click.echo("\nThe record of experiments (docs/training.md, docs/energy.md; kept to reproduce their tables):")
    for v in VARIANTS.values():
        if v.name not in RECOMMENDED:
            click.echo(line(v))
    ctx.exit(0)
