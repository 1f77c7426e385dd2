"""The board as a :class:`~bvq.controllers.base.Controller`, and the HIL-vs-Python contract.

Each tick sends one HIL_INPUT (the held ADC codes, the goal bearing, the contact flag: exactly
what :class:`~bvq.controllers.qbv.QBV` feeds ``reference.decide``) and waits for the HIL_DECISION
with the same sequence number; its duty drives the simulated wheels.
"""

from __future__ import annotations

import time

from bvq.controllers.base import Controller
from bvq.controllers.qbv import QBV
from bvq.errors import BvqError
from bvq.pipeline.reference import Decision
from bvq.telemetry import codec
from bvq.telemetry.fields import HIL_DECISION, HIL_ENTER, HIL_EXIT, HIL_INPUT


class HilController(Controller):
    knows = "the board's own bvq_decide(), fed the simulator's ADC codes and bearing over serial"

    def __init__(self, link, pwm_max: int, reply_timeout_s: float = 1.0, retries: int = 3, name: str = "Q-BV (HIL)"):
        self.link = link
        self.pwm = float(pwm_max)
        self.reply_timeout_s = reply_timeout_s
        self.retries = retries
        self.name = name
        self.decoder = codec.StreamDecoder()
        self.steps: list[Decision] = []
        self.cycles: list[int] = []
        self.round_trip_s: list[float] = []
        self.resends = 0
        self._seq = 0

    def reset(self, world) -> None:
        self.steps.clear()
        self.cycles.clear()
        self.round_trip_s.clear()
        self._seq = 0
        self.link.write(codec.encode(HIL_ENTER, {"timeout_ms": 0}))

    def memory_bytes(self) -> int:
        return 0  # the table lives on the board

    def close(self) -> None:
        self.link.write(codec.encode(HIL_EXIT, {}))

    def act(self, world, sensing) -> tuple[float, float]:
        seq = self._seq
        self._seq = (seq + 1) & 0xFFFF
        frame = codec.encode(HIL_INPUT, {
            "seq": seq, "adc_l": sensing.adc_left, "adc_r": sensing.adc_right,
            "bearing": sensing.bearing, "flags": sensing.flags,
        })
        t0 = time.monotonic()
        for attempt in range(self.retries + 1):
            if attempt:
                self.resends += 1
                # the board may have reset (DTR on open) or missed HIL_ENTER: say it again
                self.link.write(codec.encode(HIL_ENTER, {"timeout_ms": 0}))
            self.link.write(frame)
            v = self._wait(seq, time.monotonic() + self.reply_timeout_s)
            if v is not None:
                break
        else:
            raise BvqError(f"no HIL_DECISION from the board for tick {seq} after {self.retries + 1} tries "
                           f"({self.reply_timeout_s:.1f} s each): is HIL firmware running at this baud?")
        self.round_trip_s.append(time.monotonic() - t0)
        if max(abs(v["pwm_l"]), abs(v["pwm_r"])) > self.pwm:  # even with --no-compare: not this target
            raise BvqError(f"tick {seq}: the board answered duty {v['pwm_l']}/{v['pwm_r']}, beyond this "
                           f"target's +-{self.pwm:g}: is it running firmware for another target?")
        self.steps.append(Decision(v["mm_l"], v["mm_r"], v["state"], v["action"], v["pwm_l"], v["pwm_r"]))
        self.cycles.append(v["decide_cycles"])
        return v["pwm_l"] / self.pwm, v["pwm_r"] / self.pwm

    def _wait(self, seq: int, deadline: float):
        while time.monotonic() < deadline:
            for p in self.decoder.feed(self.link.read()):
                if p.message is HIL_DECISION and p.values["seq"] == seq:
                    return p.values
        return None


class RecordingQBV(QBV):
    """The pure-Python controller, keeping every tick's decision for the comparison."""

    def reset(self, world) -> None:
        super().reset(world)
        self.steps: list[Decision] = []

    def act(self, world, sensing):
        out = super().act(world, sensing)
        self.steps.append(self.last)
        return out


def compare_runs(py_steps, hil_steps, py_traj, hil_traj) -> tuple[int | None, str, bool]:
    for i, (a, b) in enumerate(zip(py_steps, hil_steps)):
        if a != b:
            return i, f"tick {i}: python {a} vs board {b}", False
    n = min(len(py_steps), len(hil_steps))
    if len(py_steps) != len(hil_steps):
        return n, f"python ran {len(py_steps)} ticks, HIL {len(hil_steps)}", False
    return None, "", list(py_traj) == list(hil_traj)
