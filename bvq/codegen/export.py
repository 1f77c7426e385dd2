"""``bvq export``: render a policy into a firmware folder for one board, atomically.

What a board's folder holds comes from its module in :mod:`bvq.boards` (a sketch folder
NAME/NAME.ino, a Makefile project, or the portable core alone). The output folder is rendered
whole into a temporary sibling and then moved into place, so a failure never leaves half a project.
A marker file records that bvq wrote the folder; any other non-empty folder needs ``force``.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Mapping

from bvq.boards import DEFAULT_BOARD, Board, BoardOptions, get_board, target_of
from bvq.codegen import cemit, render
from bvq.codegen.core import core_context, keeps_goal_w
from bvq.codegen.online import OnlineOptions, floor_for, learn_files, persist_files, trim_for
from bvq.codegen.telemetry import TelemetryOptions
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.quantize import Quantized, quantize
from bvq.pipeline.targets import TICK_HZ, TICK_US, Target
from bvq.robot import DEFAULT as DEFAULT_ROBOT
from bvq.robot import RobotProfile, on_board
from bvq.robot.curve import unit_pipeline, units

MARKER = ".bvq-export"
MARKER_TEXT = "written by `bvq export`; bvq may replace this folder on the next export\n"
DEFAULT_NAME = "bvq_robot"
#: the core's stage files (firmware_templates/stages/), one per pipeline module, beside
#: bvq_policy.c, which includes them all: hand-written ones are copied, ``.j2`` ones rendered;
#: each with the context key that must be set for the export to have that stage ("" = always)
STAGES = (("bvq_flash.h", ""), ("bvq_lut.h", ""), ("bvq_encoders.h.j2", ""), ("bvq_actions.h.j2", ""),
          ("bvq_trim.h", "trim"), ("bvq_sensor_floor.h", "floor"), ("bvq_online.h.j2", "online"),
          ("bvq_trig.h", ""), ("bvq_odometry.h.j2", ""), ("bvq_wheel_dir.h", "wheel_dir"), ("bvq_tick.h.j2", ""))


@dataclass(frozen=True)
class ExportOptions:
    name: str = DEFAULT_NAME
    #: the robot: odometry constants, encoders, goal, and (on its own board) its pins
    robot: RobotProfile = DEFAULT_ROBOT
    #: pins by role over the profile's (the CLI's pin flags)
    pins: Mapping[str, int] = field(default_factory=dict)
    fqbn: str = ""  #: the sketch's board name ("" = the board's own)
    #: the board whose ADC/PWM a bare-core (c-header) export is built for
    header_target: str = DEFAULT_BOARD
    #: serial telemetry + HIL (docs/telemetry.md); None builds without Serial
    telemetry: TelemetryOptions | None = field(default_factory=TelemetryOptions)
    #: the board learns on its own (docs/online.md); None ships the frozen int8 table
    online: OnlineOptions | None = None

    def board_options(self, board: Board) -> BoardOptions:
        """Pins for ``board``: the profile's if it is the profile's board (else the board's
        defaults), then the overrides; the profile's encoders."""
        mine = self.robot.board.pins if get_board(self.robot.board.name) is board else {}
        return BoardOptions(pins={**mine, **self.pins}, fqbn=self.fqbn, encoders=self.robot.encoders.kind,
                            driver=self.robot.drive.driver)


def pipeline_target(board: Board, opts: ExportOptions) -> Target:
    """The ADC and PWM an export decides with: the board's own, or a bare core's header target."""
    return board.target if board.target is not None else target_of(opts.header_target)


def policy_sha(p: pf.Policy) -> str:
    return json.loads(pf.dumps(p))["sha256"]


def render_files(p: pf.Policy, target: str, opts: ExportOptions | None = None) -> tuple[dict[str, str], Quantized]:
    """Every file of an export for board ``target``, as {relative path: text}, plus the quantization used."""
    opts = opts or ExportOptions()
    board = get_board(target)
    cemit.c_ident(opts.name, "--name")
    sha = policy_sha(p)  # checks every field first (the variant goes into C comments)
    if board.ticks:  # the board firmware runs a TICK_US tick (and holds a decision for decision_ticks)
        p.require_tick(TICK_US / 1e6, f"the {target} firmware", f"train with dt_s = {TICK_US / 1e6:g}")
        opts = replace(opts, robot=on_board(opts.robot, target))  # no encoder inputs: open loop
    pipe = unit_pipeline(p.pipeline(pipeline_target(board, opts)), opts.robot)  # each Sharp through its unit's LUT
    board.check_fit(pipe, opts.online is not None, opts.telemetry if board.ticks else None)
    qz = quantize(p.q)
    trim = trim_for(p, opts.online, opts.robot, pipe.target.pwm_max) if opts.online is not None else None
    # an online board is short of bytes more than of time: its LUTs compact (core.lut_context)
    every = (board if board.target is not None else get_board(opts.header_target)).online_lut_every
    ctx = dict(core_context(pipe, qz, sha, p.variant, opts.robot, every if opts.online is not None else 0),
               online=opts.online is not None, trim=trim,
               goal_w=keeps_goal_w(pipe, opts.online is not None))
    ctx["floor"] = floor_for(opts.online, pipe.target, ctx["rail"]) if opts.online is not None else None
    if ctx["floor"] is not None and any(units(opts.robot.sensors)):
        raise BvqError(f"{opts.robot.name}: its calibrated Sharp curves already read each unit right, and a learned "
                       "Sharp floor would correct them again: export with --no-floor")
    here = board.core_dir(opts.name)
    files = {here + "bvq_policy.h": render.render("bvq_policy.h.j2", ctx),
             here + "bvq_policy.c": render.render("bvq_policy.c.j2", ctx),
             **{here + out: text for out, text in stage_files(ctx).items()}}
    if opts.online is not None:
        files.update({here + k: v for k, v in learn_files(p, opts.online).items()})
    if not board.ticks:
        return files, qz
    ctx = dict(ctx, **board.context(opts.board_options(board)), board=board, name=opts.name,
               telemetry=opts.telemetry is not None,
               tick_us=TICK_US, tick_hz=TICK_HZ)
    for name in ("bvq_hooks.h", "bvq_hooks.c"):
        files[here + name] = render.render(name + ".j2", ctx)
    if opts.telemetry is not None:
        ctx.update(asdict(opts.telemetry))  # rate, timeout, baud for the README
        files.update({here + k: v for k, v in opts.telemetry.files(opts.online is not None).items()})
    if opts.online is not None:
        files.update(persist_files(board, p, opts.online, here, ctx))
    for out, tpl in board.board_files(opts.name, opts.telemetry is not None).items():
        files[out] = render.render(tpl, ctx)
    return files, qz


def stage_files(ctx: dict) -> dict[str, str]:
    """The stage headers bvq_policy.c includes, as {file name: text}, for one core context."""
    return {name.removesuffix(".j2"): render.render("stages/" + name, ctx) for name, key in STAGES
            if not key or ctx[key]}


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
