"""``bvq emulate``: run a board's firmware in its emulator, UART on a pty, until Ctrl-C."""

from __future__ import annotations

import signal
import tempfile
import threading
from pathlib import Path

import click

from bvq import atomic
from bvq.boards import DEFAULT_BOARD, get_board, names
from bvq.errors import BvqError
from bvq.hil import emulate
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy
from bvq.robot import load
from bvq.robot.curve import checked, units
from bvq.verify.runners import runner_for


@click.command("emulate")
@click.option("--target", type=click.Choice(names(lambda b: b.emulator)), default=DEFAULT_BOARD, show_default=True,
              help="the board whose firmware to run")
@click.option("--policy", "policy_path", type=click.Path(dir_okay=False), default=None,
              help="policy file [default: the shipped one]")
@click.option("--mv", type=(click.IntRange(0, 5000), click.IntRange(0, 5000)), default=None,
              help="Sharp output voltages on the left and right ADC inputs, mV (simavr boards) [920 600]")
@click.option("--keep", type=click.Path(file_okay=False), default=None,
              help="build in this folder (a new or empty one) and keep it")
@click.option("--unit-curve", help="play this Sharp unit on both inputs: A,B,C of V = A / (d + B) + C (d cm, V volts)")
@click.option("--unit", "unit_path", type=click.Path(exists=True, dir_okay=False),
              help="play the units of this profile's [sensors.*.curve] (a sensor without one: the typical unit)")
@click.option("--target-file", type=click.Path(dir_okay=False),
              help="with --unit-curve/--unit: the file naming the target's distance, cm (one number, or left "
                   "and right); the stand-in for a calibration's physical target")
def command(target, policy_path, mv, keep, unit_curve, unit_path, target_file):
    """A robot without hardware: export, build and run the firmware, print its serial port.

    Point `bvq monitor --port PORT` or `bvq hil --port PORT --target TARGET` at the port; stop
    with Ctrl-C."""
    board = get_board(target)
    path = resolve_policy(policy_path)
    if keep is not None:
        atomic.check_folder_output("--keep", keep, {"--policy": path}, empty=True)
    policy = pf.load(path)
    emulate.check_tools(board)
    unit = _unit(board, unit_curve, unit_path, target_file, mv)
    if mv is not None and not runner_for(board).sets_adc:
        raise BvqError(f"--mv sets simavr's ADC inputs; {board.name} runs in {board.emulator.kind}, "
                       "whose image sweeps its ADC")
    stop = threading.Event()
    if threading.current_thread() is threading.main_thread():  # Ctrl-C or kill: stop, clean up
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
    with tempfile.TemporaryDirectory(prefix="bvq-emulate-") as tmp:
        work = Path(keep or tmp)
        work.mkdir(parents=True, exist_ok=True)
        click.echo(f"emulate: building {board.title} firmware from {path} ...", err=True)
        with emulate.running(board, policy, work, mv or emulate.DEFAULT_MV, unit) as port:
            click.echo(f"port {port}")
            hil = f" or `bvq hil --port {port} --target {board.name} --policy {path}`" if board.hears_host else ""
            click.echo(f"emulate: {board.name} in {board.emulator.kind}; try `bvq monitor --port {port}`{hil}; "
                       "Ctrl-C stops", err=True)
            while not stop.wait(0.2):
                pass
    click.echo("emulate: stopped", err=True)


def _unit(board, unit_curve: str | None, unit_path: str | None, target_file: str | None,
          mv) -> emulate.Unit | None:
    """The units to play from the options (None: fixed voltages), each curve checked as a profile's."""
    if not (unit_curve or unit_path):
        if target_file:
            raise BvqError("--target-file says where the target is for a played unit: give --unit-curve or --unit")
        return None
    if unit_curve and unit_path:
        raise BvqError("give --unit-curve or --unit, not both")
    if mv is not None:
        raise BvqError("--mv fixes the inputs; a played unit makes them from --target-file")
    if not target_file:
        raise BvqError("a played unit needs --target-file FILE: the target's distance in cm, written by the test")
    if unit_path:
        left, right = units(load(unit_path).sensors)
    else:
        try:
            a, b, c = (float(x) for x in unit_curve.split(","))
        except ValueError:
            raise BvqError(f"--unit-curve {unit_curve}: give A,B,C (three numbers)") from None
        left = right = checked("--unit-curve", {"a": a, "b": b, "c": c}, board.target)
    return emulate.Unit(left, right, Path(target_file))
