"""``bvq hil --online-learning``: the online-learning Mega sketch in simavr on a real pty learns on
20 capped episodes, and on two that end at the goal (the terminal update on the arrival tick);
its table, read back over serial, is byte-identical to the Python fixed-point learner's on the
same episodes, and so are every trajectory and the Sharp floors (on, as the export has them)."""

from __future__ import annotations

import re

import pytest
from click.testing import CliRunner
from toolchain import require, require_file

from bvq.boards import get_board
from bvq.cli import main
from bvq.codegen.export import ExportOptions, export
from bvq.codegen.online import OnlineOptions
from bvq.pipeline import policy as pf
from bvq.pipeline.defaults import resolve_policy

pytestmark = pytest.mark.toolchain
MEGA = get_board("arduino-mega")


@pytest.fixture(scope="module")
def board(tmp_path_factory):
    require("avr-gcc", "arduino-builder", "gcc")
    require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")
    from bvq.verify.firmware import build
    from bvq.verify.tools import build_simavr_pty

    d = tmp_path_factory.mktemp("hil-online")
    export(pf.load(resolve_policy(None)), MEGA.name, d / "fw", ExportOptions(online=OnlineOptions()))
    return {"dir": d, "elf": build(MEGA, d / "fw", "bvq_robot", d / "build"),
            "harness": build_simavr_pty(d / "simavr_pty")}


@pytest.mark.parametrize("args, goals", [
    (["--online-learning", "20", "--max-steps", "150", "--seed", "0"], 0),
    (["--online-learning", "2", "--seed", "4"], 1),
])
def test_the_boards_table_is_the_python_learners(board, args, goals):
    """... and its wheel trim and Sharp floors (on by default) are the Python ones: every trajectory
    is the same, so is every duty driven, and the board's t and f after the episodes are the
    simulator's."""
    from bvq.hil.pull import Puller
    from bvq.verify.runners.simavr import SimavrBoard
    from bvq.telemetry.link import Link

    with SimavrBoard(board["harness"], MEGA.emulator.mcu, board["elf"], board["dir"] / "marks.txt") as b:
        r = CliRunner().invoke(main, ["hil", "--port", b.port, "--policy", str(resolve_policy(None)), *args])
        link = Link(b.port, 115200)  # its own loop now: no encoder edges, so no window counts
        try:
            st = Puller(link).command(0)
        finally:
            link.close()
    print("\n" + r.output.strip())
    assert r.exit_code == 0, r.output
    assert "byte-identical to the Python learner: all 160 entries" in r.output
    on = _python_learner(args)
    assert f"the Sharp floors ({on.floor.f[0]}, {on.floor.f[1]})" in r.output, r.output
    assert on.floor.f != [on.fp.start] * 2  # the simulated Sharps showed their floors
    assert int(re.search(r"(\d+) goals reached", r.output).group(1)) >= goals
    assert st["flags"] & 8 and st["trim"] == on.trim.t and st["trim_limit"] == on.tp.limit, (st, on.trim)


def _python_learner(args):
    """The simulator's learning loop on the CLI's episodes (as bvq hil's compare runs it)."""
    from bvq.boards import target_of
    from bvq.hil.episode import hil_config
    from bvq.learn.online import episode, start
    from bvq.robot import trained_for
    from bvq.sim.world import World

    pol = pf.load(resolve_policy(None))
    n, seed = int(args[1]), int(args[args.index("--seed") + 1])
    steps = int(args[args.index("--max-steps") + 1]) if "--max-steps" in args else None
    robot = trained_for(pol)
    _, on = start(pol, {"floor": True}, False, robot)
    world = World(hil_config(pol, "static", steps), pol.pipeline(target_of(robot.board.name)), record=True,
                  robot=robot)
    for s in range(seed, seed + n):
        episode(world, world.pipeline, on, s, s)
    return on
