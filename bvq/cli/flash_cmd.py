"""``bvq flash``: export a policy for a board, build it and upload it, in one command, with the
first uploader the board lists that this machine has (:mod:`bvq.boards.upload`)."""

from __future__ import annotations

import os
import subprocess
import tempfile
from pathlib import Path

import click

from bvq import atomic
from bvq.boards import DEFAULT_BOARD, Board, get_board, names
from bvq.boards.upload import UPLOADERS, Job, Uploader, choose, project_dir
from bvq.cli.options import robot_option
from bvq.codegen.export import DEFAULT_NAME, ExportOptions, export
from bvq.errors import BvqError
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import robot_for
from bvq.verify import firmware


@click.command("flash")
@click.option("--port", "-p", default=None,
              help="the board's serial port, e.g. /dev/ttyACM0 (an ST-Link needs none)")
@click.option("--target", type=click.Choice(names(lambda b: b.upload)), default=DEFAULT_BOARD, show_default=True,
              help="the board to flash")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy file [default: the shipped one]")
@robot_option
@click.option("--with", "use", type=click.Choice(sorted(UPLOADERS)), default=None,
              help="this uploader [the first of the board's that is installed]")
@click.option("--timeout", type=click.FloatRange(min=1), default=120, show_default=True,
              help="seconds the upload may take; a board silent for longer is reported as not answering")
@click.option("--keep", type=click.Path(file_okay=False), default=None,
              help="export and build in this folder (a new or empty one) and keep it")
def command(port, target, policy_path, robot_path, use, timeout, keep):
    """Export, build and upload the firmware, saying which tool did it.

    AVR boards: arduino-cli (the sketch's pinned profile), PlatformIO (its pinned environment), or
    bvq's arduino-builder build and avrdude; the ATtiny85: bvq's make build and avrdude with an ISP
    programmer, which erases the chip and writes its fuses with the image; the Blue Pill: bvq's make
    build and st-flash, OpenOCD or stm32flash."""
    board = get_board(target)
    up = choose(board, use)
    if up.needs_port(board):
        check_port(port, up)
    path = resolve_policy(policy_path)
    if keep is not None:
        atomic.check_folder_output("--keep", keep, {"--policy": path, "--robot": robot_path}, empty=True)
    policy = pf.load(path)
    robot = robot_for(policy, robot_path, str(path), board=board.name)
    with tempfile.TemporaryDirectory(prefix="bvq-flash-") as tmp:
        work = Path(keep or tmp)
        work.mkdir(parents=True, exist_ok=True)
        job = prepare(board, up, policy, robot, work, port or "")
        click.echo(f"flash: uploading to the {board.title} with {up.kind} ...")
        for cmd in up.commands(board, job):
            run_upload(up, cmd, job.port, timeout)
    built = "its own build" if up.builds else f"bvq's {board.build.kind} build"
    where = f" on {port}" if up.needs_port(board) else ""
    fuses = ", ".join(f"{name} 0x{v:02X}" for name, v in up.fuses(board))
    click.echo(f"flash: {board.title}{where} flashed with {up.kind} ({built}) from {path}"
               + (f"; fuses {fuses} written" if fuses else ""))


def check_port(port: str | None, up: Uploader) -> None:
    if not port:
        raise BvqError(f"{up.kind} writes through the board's serial port: give --port (e.g. /dev/ttyACM0)")
    if not os.path.exists(port):
        raise BvqError(f"--port {port}: no such serial port (is the board plugged in?)")


def prepare(board: Board, up: Uploader, policy, robot, work: Path, port: str) -> Job:
    """Export into ``work/firmware`` and, for an uploader that does not build, build the image."""
    out = work / "firmware"
    export(policy, board.name, out, ExportOptions(robot=robot), force=True)
    project = out / project_dir(board, up, DEFAULT_NAME)
    if up.builds:
        return Job(out, project, None, port)
    elf = firmware.build(board, out, DEFAULT_NAME, work / "build")
    image = elf if up.image == "elf" else elf.with_suffix("." + up.image)
    if not image.is_file():
        raise BvqError(f"the {board.build.kind} build left no {image.name} for {up.kind}")
    return Job(out, project, image, port)


def run_upload(up: Uploader, cmd: list[str], port: str, timeout: float) -> None:
    """One upload step; a failure or a silent board is one line with the tool's last words."""
    where = f" on {port}" if port else ""
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        raise BvqError(f"{up.kind}: the board{where} did not answer within {timeout:g} s") from None
    if r.returncode != 0:
        said = [ln.strip() for ln in (r.stderr + r.stdout).splitlines() if ln.strip() and "Thank you" not in ln]
        raise BvqError(f"{up.kind} could not write the board{where} (exit {r.returncode}): "
                       f"{said[-1] if said else 'no output'}")
