"""Re-create the monitor pictures in ``docs/`` from the generated Mega firmware in simavr::

    python -m bvq.hil.demo --out docs

Exports a fixed demo policy (a seeded random table), builds it with arduino-builder, runs
it in simavr with UART0 on a pty and the Sharp inputs at 900 / 1400 mV, and points
``bvq monitor`` at the pty for 300 frames: ``monitor_screen.svg`` (the final screen),
``monitor_log.csv`` and ``monitor_timeline.png`` (``bvq monitor --replay``).
"""

from __future__ import annotations

import argparse
import random
import tempfile
from pathlib import Path

from click.testing import CliRunner


def demo_policy():
    from bvq.pipeline.policy import Policy

    rng = random.Random(1)  # random table: turns change the dead-reckoned bearing, so the state moves
    return Policy(q=[[rng.uniform(-5, 5) for _ in range(4)] for _ in range(40)])


def main(argv=None) -> None:
    from bvq.cli import main as bvq
    from bvq.codegen.export import export
    from bvq.hil.simavr import SimavrBoard
    from bvq.verify.firmware import build_sketch
    from bvq.verify.tools import build_simavr_pty

    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="docs")
    ap.add_argument("--frames", type=int, default=300)
    a = ap.parse_args(argv)
    out = Path(a.out)
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        export(demo_policy(), "arduino-mega", t / "fw")
        elf = build_sketch(t / "fw" / "bvq_robot", t / "build")
        harness = build_simavr_pty(t / "simavr_pty")
        with SimavrBoard(harness, elf, t / "marks.txt", mv=(900, 1400), realtime=True) as b:
            r = CliRunner().invoke(bvq, ["monitor", "--port", b.port, "--frames", str(a.frames), "--no-live",
                                         "--csv", str(out / "monitor_log.csv"),
                                         "--screenshot", str(out / "monitor_screen.svg")])
        print(r.output, end="")
        r = CliRunner().invoke(bvq, ["monitor", "--replay", str(out / "monitor_log.csv"),
                                     "-o", str(out / "monitor_timeline.png")])
        print(r.output, end="")


if __name__ == "__main__":
    main()
