"""A stand-in board for tests about the host side of HIL (the GIF of a HIL run, the host's own
checks): it speaks the HIL protocol over an in-memory link and runs the Python twin of the
board's tick (:mod:`bvq.pipeline.tick`). Not a proof of the firmware: tests/hil/test_simavr.py
and test_hil_qemu.py run the real firmware in simavr and QEMU for that."""

from __future__ import annotations

from bvq.boards import target_of
from bvq.pipeline import tick as tk
from bvq.pipeline.quantize import quantize
from bvq.robot import DEFAULT
from bvq.robot.curve import unit_pipeline
from bvq.robot.profile import odo_params
from bvq.telemetry import codec
from bvq.telemetry.fields import ACK, GOAL, HIL_DECISION, HIL_ENTER, HIL_INPUT


class TwinBoard:
    """``Link``-shaped: ``write`` takes host frames, ``read`` gives the board's answers.
    ``duty_scale`` multiplies the duties it reports (to play a board of another target). It reads
    each Sharp through ``robot``'s unit LUTs, as the firmware `bvq export --robot` builds does."""

    def __init__(self, policy, robot=DEFAULT, duty_scale: int = 1):
        self.pipe = unit_pipeline(policy.pipeline(target_of(robot.board.name)), robot)
        self.q8 = quantize(policy.q).q8
        self.state = tk.BoardState.start(odo_params(robot, self.pipe.target.pwm_max), (0, 0))
        self.duty_scale = duty_scale
        self.decoder, self.out = codec.StreamDecoder(), b""

    def write(self, data: bytes) -> None:
        for p in self.decoder.feed(data):
            v = p.values
            if p.message is HIL_ENTER:
                self.state.reset(0, 0)
            elif p.message is GOAL:
                self.state.odo.set_goal(v["x_mm"], v["y_mm"])
                self.out += codec.encode(ACK, {"of_type": GOAL.type_id, "status": 0, "rx_errors": 0})
            elif p.message is HIL_INPUT:
                self.out += self._tick(v)

    def _tick(self, v) -> bytes:
        o = tk.tick(self.pipe, self.q8, self.state, v["adc_l"], v["adc_r"], v["enc_l"], v["enc_r"], v["flags"])
        d, (x, y, h) = o.decision, o.pose
        k = self.duty_scale
        return codec.encode(HIL_DECISION, {
            "seq": v["seq"], "bearing": o.bearing, "x_mm": x, "y_mm": y, "heading": h, "mm_l": d.mm_left,
            "mm_r": d.mm_right, "state": d.state, "action": d.action, "mem_l": o.memory[0], "mem_r": o.memory[1], "pwm_l": max(-32768, min(32767, o.driven[0] * k)),
            "pwm_r": max(-32768, min(32767, o.driven[1] * k)), "status": int(o.fault) | int(o.arrived) << 1,
            "decide_cycles": 0})

    def read(self) -> bytes:
        out, self.out = self.out, b""
        return out

    def close(self) -> None:
        pass
