"""``bvq export``: render a policy into a firmware folder for one target, atomically.

Targets: ``arduino-mega`` (sketch folder NAME/NAME.ino), ``stm32f103`` (bare-metal Makefile
project), ``c-header`` (the portable core alone). The output folder is rendered whole into a
temporary sibling and then moved into place, so a failure never leaves half a project.
A marker file records that bvq wrote the folder; any other non-empty folder needs ``force``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

from bvq.codegen import cemit, mega, render
from bvq.codegen.core import CoreOptions, core_context
from bvq.codegen.telemetry import TelemetryOptions
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.quantize import Quantized, quantize
from bvq.pipeline.targets import TICK_HZ, TICK_US

EXPORT_TARGETS = ("arduino-mega", "stm32f103", "c-header")
MARKER = ".bvq-export"
MARKER_TEXT = "written by `bvq export`; bvq may replace this folder on the next export\n"
DEFAULT_NAME = "bvq_robot"
DEFAULT_FQBN = "arduino:avr:mega:cpu=atmega2560"
#: vendor:arch:board[:option=value[,option=value...]], printed unquoted into sketch.yaml
_FQBN = re.compile(r"[\w.-]+:[\w.-]+:[\w.-]+(:[\w.-]+=[\w.-]+(,[\w.-]+=[\w.-]+)*)?\Z", re.ASCII)


@dataclass(frozen=True)
class ExportOptions:
    name: str = DEFAULT_NAME
    pins: mega.MotorPins = field(default_factory=mega.MotorPins)
    core: CoreOptions = field(default_factory=CoreOptions)
    fqbn: str = DEFAULT_FQBN
    #: ADC/PWM of the pipeline a c-header export is built for
    header_target: str = "arduino-mega"
    #: serial telemetry + HIL (docs/telemetry.md); None builds without Serial
    telemetry: TelemetryOptions | None = field(default_factory=TelemetryOptions)


def pipeline_target(target: str, opts: ExportOptions) -> str:
    if target not in EXPORT_TARGETS:
        raise BvqError(f"unknown export target {target!r} (choose from {', '.join(EXPORT_TARGETS)})")
    return opts.header_target if target == "c-header" else target


def policy_sha(p: pf.Policy) -> str:
    return json.loads(pf.dumps(p))["sha256"]


def render_files(p: pf.Policy, target: str, opts: ExportOptions | None = None) -> tuple[dict[str, str], Quantized]:
    """Every file of an export, as {relative path: text}, plus the quantization used."""
    opts = opts or ExportOptions()
    cemit.c_ident(opts.name, "--name")
    if not isinstance(opts.fqbn, str) or not _FQBN.match(opts.fqbn):
        raise BvqError(f"--fqbn {opts.fqbn!r} is not a board name like {DEFAULT_FQBN}")
    sha = policy_sha(p)  # checks every field first (the variant goes into C comments)
    if target != "c-header":  # the board firmware decides every TICK_US tick
        ticks = p.decision_ticks
        if ticks != 1:
            raise BvqError(f"policy decides every {ticks} ticks but the {target} firmware decides every tick: "
                           "train a variant that decides every tick (decision_ticks 1)")
        p.require_tick(TICK_US / 1e6, f"the {target} firmware", f"train with dt_s = {TICK_US / 1e6:g}")
    pipe = p.pipeline(pipeline_target(target, opts))
    qz = quantize(p.q)
    ctx = core_context(pipe, qz, sha, p.variant, opts.core)
    core = {
        "bvq_policy.h": render.render("bvq_policy.h.j2", ctx),
        "bvq_policy.c": render.render("bvq_policy.c.j2", ctx),
    }
    if target == "c-header":
        return core, qz
    hooks = {
        "bvq_hooks.h": render.render("bvq_hooks.h.j2", ctx),
        "bvq_hooks.c": render.render("bvq_hooks.c.j2", ctx),
    }
    ctx = dict(ctx, name=opts.name, fqbn=opts.fqbn, telemetry=opts.telemetry is not None,
               tick_us=TICK_US, tick_hz=TICK_HZ)
    if target == "arduino-mega":
        ctx["pins"] = mega.check_pins(opts.pins)
        ctx["cycle_timer"] = mega.cycle_timer(opts.pins)
        ctx["cycle_timer_pins"] = mega.timer_pins(ctx["cycle_timer"])
        d = opts.name + "/"
        link = opts.telemetry.files() if opts.telemetry else {}
        files = {d + k: v for k, v in {**core, **hooks, **link}.items()}
        if link:
            files[d + "bvq_port_serial.cpp"] = render.render("arduino/bvq_port_serial.cpp.j2", ctx)
        files[d + opts.name + ".ino"] = render.render("arduino/sketch.ino.j2", ctx)
        files[d + "sketch.yaml"] = render.render("arduino/sketch.yaml.j2", ctx)
        return files, qz
    link = opts.telemetry.files() if opts.telemetry else {}
    if link:
        ctx.update(asdict(opts.telemetry))  # rate, timeout, baud for the README
        link["bvq_port_usart1.h"] = render.render("stm32/bvq_port_usart1.h.j2", ctx)
        link["bvq_port_usart1.c"] = render.render("stm32/bvq_port_usart1.c.j2", ctx)
    files = {"src/" + k: v for k, v in {**core, **hooks, **link}.items()}
    for tpl, out in (
        ("stm32/main.c.j2", "src/main.c"),
        ("stm32/board.h.j2", "src/board.h"),
        ("stm32/startup.c.j2", "src/startup.c"),
        ("stm32/stm32f103c8.ld.j2", "stm32f103c8.ld"),
        ("stm32/Makefile.j2", "Makefile"),
        ("stm32/README.md.j2", "README.md"),
    ):
        files[out] = render.render(tpl, ctx)
    return files, qz


def write_tree(out_dir: str | Path, files: dict[str, str], force: bool = False) -> Path:
    """Write ``files`` as the whole content of ``out_dir``, atomically, with the marker."""
    out = Path(out_dir)
    if out.exists():
        if not out.is_dir():
            raise BvqError(f"{out}: exists and is not a folder")
        if any(out.iterdir()) and not (out / MARKER).is_file() and not force:
            raise BvqError(f"{out}: folder is not empty and was not written by bvq export (use --force to replace it)")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    try:
        for rel, text in sorted(files.items()):
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8", newline="\n")
        (tmp / MARKER).write_text(MARKER_TEXT, encoding="utf-8")
        os.chmod(tmp, 0o755)
        old = None
        if out.exists():
            old = out.with_name(f".{out.name}.old-{os.getpid()}")
            os.replace(out, old)
        os.replace(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def export(p: pf.Policy, target: str, out_dir: str | Path, opts: ExportOptions | None = None, force: bool = False) -> tuple[Path, Quantized, dict[str, str]]:
    files, qz = render_files(p, target, opts)
    return write_tree(out_dir, files, force), qz, files


def quantization_report(qz: Quantized) -> str:
    """Lines for the user: scale, greedy agreement, states whose action changed."""
    n = len(qz.q8)
    lines = [
        f"int8, per-state scale {min(qz.scales):.4g}..{max(qz.scales):.4g}: {qz.rule}",
        f"greedy-action agreement float vs int8: {n - len(qz.changed)}/{n} states ({100 * qz.agreement:.1f} %)",
    ]
    if qz.changed:
        lines.append("changed states: " + " ".join(map(str, qz.changed)))
    if qz.float_ties:
        lines.append(f"{len(qz.float_ties)} states tie in float (lowest index wins in both): "
                     + " ".join(map(str, qz.float_ties[:20])) + (" ..." if len(qz.float_ties) > 20 else ""))
    return "\n".join(lines)
