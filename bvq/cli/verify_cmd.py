"""``bvq verify``: prove the generated C decides exactly as the Python reference, everywhere."""

from __future__ import annotations

import click

from bvq.codegen.defaults import resolve_policy
from bvq.codegen.export import quantization_report
from bvq.pipeline import policy as pf
from bvq.pipeline.quantize import quantize
from bvq.verify import bitexact, firmware, tools


@click.command("verify")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy JSON (default: the shipped one)")
@click.option("--quick", is_flag=True, help="sampled 10-bit domain and 10^5 12-bit vectors instead of the full run")
@click.option("--firmware/--no-firmware", default=True, show_default=True,
              help="also build the Mega sketch (run it in simavr) and the STM32 project")
@click.option("--strict", is_flag=True, help="a check skipped for a missing tool is a failure")
@click.option("--keep", type=click.Path(file_okay=False), default=None, help="keep build files in this folder (a new or empty one)")
def command(policy_path, quick, firmware, strict, keep) -> None:
    """Run the generated core on host gcc, simavr (ATmega2560) and qemu (Cortex-M3) against the reference."""
    from pathlib import Path
    import tempfile

    from bvq import atomic

    path = resolve_policy(policy_path)
    if keep is not None:
        atomic.check_folder_output("--keep", keep, {"--policy": path}, empty=True)
    policy = pf.load(path)
    click.echo(f"policy {path}")
    click.echo(quantization_report(quantize(policy.q)))
    sizes = bitexact.Sizes(full_grid_10bit=not quick, random_host=100_000 if quick else 1_000_000)
    with tempfile.TemporaryDirectory(prefix="bvq-verify-") as tmp:
        work = Path(keep or tmp)
        rows = bitexact.verify(policy, sizes, work / "core")
        if firmware:
            rows += firmware_rows(policy, work)
    click.echo("")
    click.echo(bitexact.table(rows))
    bad = [r for r in rows if r.status == "FAIL" or (strict and r.status == "skipped")]
    if bad:
        raise SystemExit(1)


def firmware_rows(policy: pf.Policy, work) -> list[bitexact.Row]:
    """Every board's firmware built; on each distinct simavr MCU the sketch also runs, tick by
    tick against the reference (OCRnx, direction pins, bearing, the fault stop)."""
    from bvq.boards import all_boards
    from bvq.codegen.export import export

    rows, ran = [], set()
    runnable = firmware.sketch_boards()
    for b in all_boards():
        if b.build is None:
            continue
        if b in runnable and b.emulator.mcu not in ran:
            if m := tools.missing(*b.build.tools, "gcc", "libsimavr"):
                rows.append(bitexact.skipped(f"sketch in simavr {b.emulator.mcu}", b.name, m))
                continue
            ran.add(b.emulator.mcu)
            rows.append(_sketch_row(policy, work, b))
        elif m := tools.missing(*b.build.tools):
            rows.append(bitexact.skipped("firmware build", b.name, m))
        else:
            out = work / f"build-{b.name}"
            export(policy, b.name, out, force=True)
            elf = firmware.build(b, out, "bvq_robot", work / f"obj-{b.name}")
            rows.append(bitexact.Row("firmware build", b.name, 0, 0, "ok", f"built {elf.name}"))
    return rows


def _sketch_row(policy, work, board) -> bitexact.Row:
    ticks, _ = firmware.run_sketch(policy, work / f"sketch-{board.name}", board=board.name)
    bad = sum(1 for t in ticks if not (t.pins_ok and t.decision_ok and t.bearing_ok))
    dec = [t.decide_cycles for t in ticks]
    tk = [t.tick_cycles for t in ticks]
    mhz = board.target.f_cpu_hz / 1e6
    note = (f"{len(ticks)} ticks, {sum(t.fault for t in ticks)} in sensor fault; decide {min(dec)}-{max(dec)} cycles "
            f"({min(dec) / mhz:.1f}-{max(dec) / mhz:.1f} us), tick {min(tk)}-{max(tk)} cycles "
            f"({min(tk) / mhz:.0f}-{max(tk) / mhz:.0f} us) at {mhz:.0f} MHz")
    return bitexact.Row(f"sketch in simavr {board.emulator.mcu} (OCRnx, pins)", board.name, len(ticks), bad,
                        "ok" if bad == 0 else "FAIL", note)
