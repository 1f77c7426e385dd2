"""The board as a :class:`~bvq.controllers.base.Controller`, and the HIL-vs-Python contract.

At the start of an episode the board enters HIL mode (which puts its odometry at the start pose)
and gets the episode's goal in a GOAL frame, acknowledged. Each tick then sends one HIL_INPUT:
the held ADC codes, the simulated wheel-encoder counters and the contact flag, and waits for the
HIL_DECISION with the same sequence number: the board's own pose, bearing and arrival from its
odometry, its decision and the duties it drove, which drive the simulated wheels. The Python run
it is compared with is the same world's own odometry (the pipeline's twin) and
:class:`~bvq.controllers.qbv.QBV`.
"""

from __future__ import annotations

import time
from typing import NamedTuple

from bvq.boards import get_board
from bvq.controllers.base import Controller
from bvq.controllers.qbv import QBV
from bvq.errors import BvqError
from bvq.pipeline.reference import Decision
from bvq.telemetry import codec
from bvq.telemetry.fields import ACK, GOAL, HIL_DECISION, HIL_ENTER, HIL_EXIT, HIL_INPUT


class HilStep(NamedTuple):
    """One tick as compared: the decision, and the board's estimate behind it."""

    decision: Decision
    bearing: int
    pose: tuple[int, int, int]  #: x mm, y mm, heading binary angle
    arrived: bool
    memory: tuple[int, int]  #: the memory stage's counters (0, 0 without a memory)


def check_hears_host(board_name: str, port: str) -> None:
    """HIL sends the board its inputs every tick: a board whose link only talks (no receive line,
    ``Board.hears_host`` False) is refused before its port opens."""
    if not get_board(board_name).hears_host:
        raise BvqError(f"{board_name}: its firmware's link only talks (no receive line), so it cannot take "
                       f"HIL inputs; watch it with `bvq monitor --port {port}`, or run HIL on another board")


class HilController(Controller):
    knows = "the board's own tick (odometry, bearing, bvq_decide), fed the simulator's ADC codes and encoder counts"

    def __init__(self, link, pwm_max: int, reply_timeout_s: float = 1.0, retries: int = 3, name: str = "Q-BV (HIL)"):
        self.link = link
        self.pwm = float(pwm_max)
        self.reply_timeout_s = reply_timeout_s
        self.retries = retries
        self.name = name
        self.decoder = codec.StreamDecoder()
        self.steps: list[HilStep] = []
        self.cycles: list[int] = []
        self.round_trip_s: list[float] = []
        self.resends = 0
        self._seq = 0

    def reset(self, world) -> None:
        self.steps.clear()
        self.cycles.clear()
        self.round_trip_s.clear()
        self._seq = 0
        self._goal = _goal_mm(world) if world is not None else {"x_mm": 3000, "y_mm": 0}  # no world: far ahead
        self._enter()

    def _enter(self) -> None:
        """HIL mode from the start pose, and the episode's goal, acknowledged."""
        self.link.write(codec.encode(HIL_ENTER, {"timeout_ms": 0}))
        self.link.write(codec.encode(GOAL, self._goal))
        deadline = time.monotonic() + self.reply_timeout_s
        while time.monotonic() < deadline:
            for p in self.decoder.feed(self.link.read()):
                if p.message is ACK and p.values["of_type"] == GOAL.type_id:
                    return
        raise BvqError(f"the board did not acknowledge the goal within {self.reply_timeout_s:.1f} s: is HIL firmware "
                       "of this protocol version running at this baud?")

    def memory_bytes(self) -> int:
        return 0  # the table lives on the board

    def close(self) -> None:
        self.link.write(codec.encode(HIL_EXIT, {}))

    def act(self, world, sensing) -> tuple[float, float]:
        seq = self._seq
        self._seq = (seq + 1) & 0xFFFF
        frame = codec.encode(HIL_INPUT, {
            "seq": seq, "adc_l": sensing.adc_left, "adc_r": sensing.adc_right,
            "enc_l": sensing.enc_left, "enc_r": sensing.enc_right, "flags": sensing.flags,
        })
        t0 = time.monotonic()
        for attempt in range(self.retries + 1):
            if attempt:
                self.resends += 1
                # the board may have reset (DTR on open) or missed HIL_ENTER: say it again
                # (only before the first tick: later the pose would restart from zero)
                if not self.steps:
                    self._enter()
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
        d = Decision(v["mm_l"], v["mm_r"], v["state"], v["action"], v["pwm_l"], v["pwm_r"])
        self.steps.append(HilStep(d, v["bearing"], (v["x_mm"], v["y_mm"], v["heading"]), bool(v["status"] & 2),
                                  (v["mem_l"], v["mem_r"])))
        self.cycles.append(v["decide_cycles"])
        return v["pwm_l"] / self.pwm, v["pwm_r"] / self.pwm

    def _wait(self, seq: int, deadline: float):
        while time.monotonic() < deadline:
            for p in self.decoder.feed(self.link.read()):
                if p.message is HIL_DECISION and p.values["seq"] == seq:
                    return p.values
        return None


def _goal_mm(world) -> dict[str, int]:
    """The episode's goal as the world's board estimate holds it (mm from the start pose)."""
    o = world.board.odo
    return {"x_mm": o.gx >> 8, "y_mm": o.gy >> 8}


class RecordingQBV(QBV):
    """The pure-Python controller, keeping every tick's decision and the world's twin estimate
    (the board's driven duty is the decision's: the episode ends at arrival, and a simulated
    sensor never sits at a rail)."""

    def reset(self, world) -> None:
        super().reset(world)
        self.steps: list[HilStep] = []

    def act(self, world, sensing):
        out = super().act(world, sensing)
        b = world.board
        self.steps.append(HilStep(self.last, sensing.bearing, b.odo.pose_mm, b.odo.arrived,
                                  (b.memory.left, b.memory.right)))
        return out


def compare_runs(py_steps, hil_steps, py_traj, hil_traj) -> tuple[int | None, str, bool]:
    for i, (a, b) in enumerate(zip(py_steps, hil_steps)):
        if a != b:
            return i, f"tick {i}: python {a} vs board {b}", False
    n = min(len(py_steps), len(hil_steps))
    if len(py_steps) != len(hil_steps):
        return n, f"python ran {len(py_steps)} ticks, HIL {len(hil_steps)}", False
    return None, "", list(py_traj) == list(hil_traj)
