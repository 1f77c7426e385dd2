"""Re-create the monitor pictures in ``docs/`` from the generated Mega firmware in simavr::

    python -m bvq.hil.demo --out docs

Exports a fixed demo policy (a seeded random table) for the shipped robot without encoders (the
board's open-loop odometry integrates its own duties, so the pose and the bearing move while
the wheels stand still in simavr), builds it with arduino-builder, runs
it in simavr with UART0 on a pty and the Sharp inputs at 900 / 1400 mV, and runs what
``bvq monitor`` runs on the pty for 300 frames: ``monitor_screen.svg`` (the final screen),
``monitor_log.csv`` and ``monitor_timeline.png`` (``bvq monitor --replay``).
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import replace
from pathlib import Path

from bvq.boards import DEFAULT_BOARD, get_board
from bvq.codegen.export import ExportOptions, export
from bvq.pipeline.actions import ACTION_SETS
from bvq.robot import DEFAULT as DEFAULT_ROBOT
from bvq.telemetry.monitor import watch
from bvq.telemetry.replay import plot_timeline
from bvq.verify import random_policy
from bvq.verify.firmware import build
from bvq.verify.runners.simavr import SimavrBoard
from bvq.verify.tools import build_simavr_pty


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="docs")
    ap.add_argument("--frames", type=int, default=300)
    a = ap.parse_args(argv)
    out = Path(a.out)
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        # a random table: its turns change the odometric bearing, so the state moves
        board = get_board(DEFAULT_BOARD)
        robot = replace(DEFAULT_ROBOT, encoders=replace(DEFAULT_ROBOT.encoders, kind="none"))
        export(random_policy.make(seed=1), board.name, t / "fw", ExportOptions(robot=robot))
        elf = build(board, t / "fw", "bvq_robot", t / "build")
        harness = build_simavr_pty(t / "simavr_pty")
        names = [x.name for x in ACTION_SETS["paper"].actions]
        log, png = out / "monitor_log.csv", out / "monitor_timeline.png"
        with SimavrBoard(harness, board.emulator.mcu, elf, t / "marks.txt", mv=(900, 1400), realtime=True) as b:
            watch(b.port, 115200, str(log), None, a.frames, names, False, str(out / "monitor_screen.svg"),
                  lambda line, err=False: print(line))
        print(f"monitor: plotted {plot_timeline(log, png, names)} frames from {log} to {png}")


if __name__ == "__main__":
    main()
