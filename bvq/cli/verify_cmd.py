"""``bvq verify``: prove the generated C computes exactly what the Python reference does, everywhere."""

from __future__ import annotations

import os
import tempfile
from dataclasses import replace
from pathlib import Path

import click

from bvq import atomic
from bvq.boards import all_boards
from bvq.cli.options import robot_option
from bvq.codegen.export import ExportOptions, export, quantization_report
from bvq.codegen.online import OnlineOptions
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.pipeline.quantize import quantize
from bvq.robot import robot_for
from bvq.robot.curve import units
from bvq.verify import bitexact, firmware, learncheck, sketch, tools
from bvq.verify.rows import Row, skipped, table
from bvq.verify.runners import runner_for


@click.command("verify")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy JSON (default: the shipped one)")
@robot_option
@click.option("--quick", is_flag=True,
              help="sampled domains (10^5 vectors and ticks, atan2 on every 64th column) instead of the full run")
@click.option("--firmware/--no-firmware", default=True, show_default=True,
              help="also build every board's firmware and run each AVR sketch in simavr")
@click.option("--strict", is_flag=True, help="a check skipped for a missing tool is a failure")
@click.option("--keep", type=click.Path(file_okay=False), default=None, help="keep build files in this folder (a new or empty one)")
@click.option("--online-learning", is_flag=True,
              help="instead: the board's fixed-point Q-learner (bvq_learn.c) against pipeline/learner.py, and "
                   "the online-learning tick against pipeline/tick.py; a skip fails with --strict or CI=true")
def command(policy_path, robot_path, quick, firmware, strict, keep, online_learning) -> None:
    """Run the generated core (decisions and the whole tick: odometry, atan2, arrival, guard) on host
    gcc, in simavr and in QEMU against the Python reference; build and run the firmware."""
    path = resolve_policy(policy_path)
    if keep is not None:
        atomic.check_folder_output("--keep", keep, {"--policy": path, "--robot": robot_path}, empty=True)
    policy = pf.load(path)
    robot = robot_for(policy, robot_path, str(path))
    click.echo(f"policy {path}, robot {robot.name} ({robot.encoders.kind} encoders)")
    if online_learning:
        return online(policy, robot, quick, strict, keep)
    click.echo(quantization_report(quantize(policy.q)))
    sizes = bitexact.Sizes(full_grid_10bit=not quick, random_host=100_000 if quick else 1_000_000,
                           ticks_host=100_000 if quick else 1_000_000, atan2_stride=64 if quick else 1)
    with tempfile.TemporaryDirectory(prefix="bvq-verify-") as tmp:
        work = Path(keep or tmp)
        rows = bitexact.verify(policy, sizes, work / "core", robot)
        if firmware:
            rows += firmware_rows(policy, robot, work)
    click.echo("")
    click.echo(table(rows))
    bad = [r for r in rows if r.status == "FAIL" or (strict and r.status == "skipped")]
    if bad:
        raise SystemExit(1)


def online(policy: pf.Policy, robot, quick: bool, strict: bool, keep: str | None) -> None:
    """The learner's rows, then the online-learning core's whole tick; exit 1 on a mismatch, or on
    a skip under --strict or in CI (a green CI run must have run every platform)."""
    n = 100_000 if quick else 1_000_000
    sizes = learncheck.LearnSizes(updates_host=n, decides_host=n // 5, rewards_host=n // 5, isqrt_host=n)
    work = Path(keep) if keep else None
    rows = learncheck.verify_learner(policy, sizes, work)
    # a calibrated robot's Sharps read right already: its board learns no floor (bvq export --no-floor)
    opts = OnlineOptions(floor=not any(units(robot.sensors)))
    rows += bitexact.verify_online_ticks(policy, bitexact.Sizes(ticks_host=n), work and work / "ticks", robot, opts)
    click.echo("")
    click.echo(table(rows))
    ci = os.environ.get("CI", "").lower() in ("1", "true", "yes")
    if any(r.status == "skipped" for r in rows) and (strict or ci):
        click.echo(f"online learning: a platform was skipped (missing tool) under {'--strict' if strict else 'CI'}",
                   err=True)
        raise SystemExit(1)
    if any(r.status == "FAIL" for r in rows):
        raise SystemExit(1)


def firmware_rows(policy: pf.Policy, robot, work) -> list[Row]:
    """Every board's firmware built; on each distinct simavr MCU the sketch also runs, tick by
    tick against the twin (encoder counts, pose, bearing, arrival, OCRnx, direction pins, the stops)."""
    rows, ran = [], set()
    runnable = sketch.sketch_boards()
    for b in all_boards():
        if b.build is None:
            continue
        if b in runnable and b.emulator.mcu not in ran:
            if m := tools.missing(*b.build.tools, *runner_for(b).tools):
                rows.append(skipped(f"sketch in simavr {b.emulator.mcu}", b.name, m))
                continue
            ran.add(b.emulator.mcu)
            rows.append(_sketch_row(policy, robot, work, b))
        elif m := tools.missing(*b.build.tools):
            rows.append(skipped("firmware build", b.name, m))
        else:
            out = work / f"build-{b.name}"
            on_b = replace(robot, board=replace(robot.board, name=b.name, pins={}))
            export(policy, b.name, out, ExportOptions(robot=on_b), force=True)
            elf = firmware.build(b, out, "bvq_robot", work / f"obj-{b.name}")
            rows.append(Row("firmware build", b.name, 0, 0, "ok", f"built {elf.name}"))
    return rows


def _sketch_row(policy, robot, work, board) -> Row:
    ticks, _ = sketch.run_sketch(policy, work / f"sketch-{board.name}", robot=robot, board=board.name)
    bad = sum(1 for t in ticks if not t.ok)
    dec = [t.decide_cycles for t in ticks]
    tk = [t.tick_cycles for t in ticks]
    own = [t.tick_cycles - t.tick_isr_cycles for t in ticks]
    isr = [t.isr_cycles for t in ticks if t.isr_count]
    mhz = board.target.f_cpu_hz / 1e6
    note = (f"{len(ticks)} ticks, {sum(t.fault for t in ticks)} in sensor fault, {sum(t.arrived for t in ticks)} "
            f"arrived; decide {min(dec)}-{max(dec)} cycles ({min(dec) / mhz:.1f}-{max(dec) / mhz:.1f} us), tick "
            f"{min(tk)}-{max(tk)} cycles ({min(tk) / mhz:.0f}-{max(tk) / mhz:.0f} us; its own "
            f"{min(own)}-{max(own)}, {min(own) / mhz:.0f}-{max(own) / mhz:.0f} us) at {mhz:.0f} MHz; ADC interrupt "
            f"<= {max(t.adc_isr_max for t in ticks)} cycles"
            + (f"; encoder interrupt {max(isr)} cycles vector to reti" if isr else ""))
    return Row(f"sketch in simavr {board.emulator.mcu} (counts, odometry, OCRnx, pins)", board.name, len(ticks), bad,
               "ok" if bad == 0 else "FAIL", note)
