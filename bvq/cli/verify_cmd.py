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
    sizes = bitexact.Sizes(full_grid_10bit=not quick, random_12bit=100_000 if quick else 1_000_000)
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
    rows = []
    if m := tools.missing("arduino-builder", "avr-gcc", "gcc", "libsimavr"):
        rows.append(bitexact.skipped("Mega sketch in simavr", "arduino-mega", m))
    else:
        ticks, _ = firmware.run_sketch(policy, work / "sketch")
        bad = sum(1 for t in ticks if not (t.pins_ok and t.decision_ok and t.bearing_ok))
        dec = [t.decide_cycles for t in ticks]
        tk = [t.tick_cycles for t in ticks]
        note = (f"{len(ticks)} ticks, {sum(t.fault for t in ticks)} in sensor fault; decide {min(dec)}-{max(dec)} cycles "
                f"({min(dec) / 16:.1f}-{max(dec) / 16:.1f} us), tick {min(tk)}-{max(tk)} cycles "
                f"({min(tk) / 16:.0f}-{max(tk) / 16:.0f} us) at 16 MHz")
        rows.append(bitexact.Row("Mega sketch in simavr (OCRnx, pins)", "arduino-mega", len(ticks), bad,
                                 "ok" if bad == 0 else "FAIL", note))
    if m := tools.missing("arm-none-eabi-gcc", "make"):
        rows.append(bitexact.skipped("STM32 project make", "stm32f103", m))
    else:
        from bvq.codegen.export import export

        out = work / "stm32"
        export(policy, "stm32f103", out, force=True)
        elf = firmware.build_stm32(out, "bvq_robot")
        rows.append(bitexact.Row("STM32 project make", "stm32f103", 0, 0, "ok", f"built {elf.name}"))
    return rows
