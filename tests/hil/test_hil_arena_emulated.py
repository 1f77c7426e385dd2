"""Two emulated boards of two targets in one arena: the Uno's firmware in simavr and the Blue
Pill's in QEMU, each on its own pty; each board's decisions, odometry and arrival must be the
Python run's, tick for tick (``bvq hil --port P1 --port P2``)."""

from __future__ import annotations

import pytest
from click.testing import CliRunner
from toolchain import hil_policy, require, require_file

from bvq.boards import get_board
from bvq.cli import main
from bvq.codegen.export import export
from bvq.pipeline import policy as pf

pytestmark = pytest.mark.toolchain


def test_a_simavr_uno_and_a_qemu_blue_pill_drive_one_arena_as_python_does(tmp_path):
    require("avr-gcc", "arduino-builder", "gcc", "arm-none-eabi-gcc", "make", "qemu-system-arm")
    require_file("/usr/include/simavr/parts/uart_pty.h", "simavr's uart_pty (libsimavr-dev)")
    from bvq.verify.firmware import build
    from bvq.verify.runners import runner_for
    from bvq.verify.runners.qemu import QemuBoard
    from bvq.verify.runners.simavr import SimavrBoard
    from bvq.verify.tools import build_simavr_pty

    pol = hil_policy()
    pf.save(pol, tmp_path / "policy.json")
    uno, pill = get_board("arduino-uno"), get_board("stm32f103")
    export(pol, "arduino-uno", tmp_path / "uno")
    uno_elf = build(uno, tmp_path / "uno", "bvq_robot", tmp_path / "uno-build")
    export(pol, "stm32f103", tmp_path / "pill")
    pill_elf = runner_for(pill).image(pill, tmp_path / "pill", "bvq_robot")
    harness = build_simavr_pty(tmp_path / "simavr_pty")
    with SimavrBoard(harness, uno.emulator.mcu, uno_elf, tmp_path / "marks.txt") as a, \
            QemuBoard(pill.emulator.machine, pill_elf, tmp_path / "qemu.out") as b:
        r = CliRunner().invoke(main, ["hil", "--port", a.port, "--port", b.port, "--target", "arduino-uno",
                                      "--target", "stm32f103", "--policy", str(tmp_path / "policy.json"),
                                      "--scenario", "swap", "--seed", "3", "--max-steps", "150"])
    print("\n" + r.output)
    assert r.exit_code == 0, (r.output, r.stderr)
    assert "every board identical to the pure-Python run: 150/150, 150/150 ticks" in r.output
