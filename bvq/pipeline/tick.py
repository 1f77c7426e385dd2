"""One control tick of the board, whole, in integer Python: what ``bvq_sense``, ``bvq_decide`` and
``bvq_settle`` in the generated C do, line for line, and in the same order.

    sense:   the encoder counters (or the duties driven last tick) step the odometry; the
             bearing and the arrival come from it; the rail guard counts; the memory stage
             (:func:`memory_update`, if the encoder has a memory) sets its flag bit
    decide:  :func:`bvq.pipeline.reference.decide` on the ADC codes, the bearing and the flags
    settle:  the decision period (:func:`hold`), then the duties driven: the decision's, or 0
             and 0 on a fault or after arrival (the motors stop), a negative one as 0 on a
             forward-only board (``Target.forward_only``: the ATtiny85); they are what the
             open-loop odometry integrates next tick; with a single-channel encoder they step
             the wheels' direction (:mod:`bvq.pipeline.wheel_dir`) the next tick's edges count by

**Decision period.** With ``decision_ticks = N`` the table's choice of the tick after a reset,
and of every N-th tick after it, is held for N ticks: on the N - 1 ticks between, the action is
the held one and its duty is :func:`bvq.pipeline.reference.duty` on *this* tick's distances (the
reflex acts every tick); the state reported is this tick's. The count runs on through faults
and arrival. N = 1 decides every tick (the C has no hold code then).

**Learning** (an online-learning export, :class:`Online`). The decision period's fresh choice
comes from the board's learner (:class:`bvq.pipeline.learner.Learning`) on its live int16 table
instead of the int8 table's argmax, in :func:`bvq.learn.online.episode`'s order: every tick the
contact flag is latched (``see``); on a decision tick (the hold has run out) and not arrived,
``decide(state, d, False)`` with ``d = goal_mm(last_d2)``, the goal's distance by this tick's
odometry, updates the decision that ends and chooses the next, which is held; on the tick the
board arrives (arrived now, not at the last tick) ``decide(state, d, True)`` makes the terminal
update, whatever the hold's count. While arrived the learner rests: the hold keeps its action
and its count runs on. Faults do not stop it. ``bvq_reset`` begins a new episode. On a robot
with encoders the wheel trim (:mod:`bvq.pipeline.trim`, :meth:`Online.drive`) closes its window
on the decision tick (before the learner's choice is driven) and scales the duties driven. A
board that learns its Sharp floor (:mod:`bvq.pipeline.sensor_floor`, :meth:`Online.read`) learns
from the raw codes after the guard, and the memory stage and the decision read the corrected ones.

**Rail guard.** A code within ``adc_max >> RAIL_SHIFT`` of either rail (Mega: <= 7 or >= 1016)
on *either* sensor counts one tick (saturating at ``FAULT_TICKS``); any tick with both sensors
off the rails resets the count to 0; the motors are off while the count is ``FAULT_TICKS``.
A Sharp output never sits there (0.3-3.2 V): it is a cut or shorted wire.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple, Sequence

from bvq.pipeline import learner as fx
from bvq.pipeline import reference
from bvq.pipeline import sensor_floor as sf
from bvq.pipeline import trim as wt
from bvq.pipeline import wheel_dir as wd
from bvq.pipeline.odometry import Odometry, OdoParams
from bvq.pipeline.spec import Pipeline

RAIL_SHIFT = 7  #: codes this close to a rail are a wiring fault
FAULT_TICKS = 3  #: ticks in a row at a rail before the motors stop


def at_rail(p: Pipeline, adc: int) -> bool:
    rail = p.target.adc_max >> RAIL_SHIFT
    return adc <= rail or adc >= p.target.adc_max - rail


def guard_update(p: Pipeline, count: int, adc_l: int, adc_r: int) -> int:
    """The rail guard's count after one tick (fault while it is FAULT_TICKS)."""
    if at_rail(p, adc_l) or at_rail(p, adc_r):
        return count + 1 if count < FAULT_TICKS else count
    return 0


@dataclass
class Hold:
    """The decision period's memory: the held action and the ticks it has left."""

    action: int = 0
    left: int = 0


def hold(p: Pipeline, h: Hold, d: reference.Decision, bearing: int) -> reference.Decision:
    """This tick's decision under the period: a fresh one (then held), or the held action."""
    if h.left:
        h.left -= 1
        left, right = reference.duty(p, h.action, d.mm_left, d.mm_right, bearing)
        return d._replace(action=h.action, duty_left=left, duty_right=right)
    h.action, h.left = d.action, p.decision_ticks - 1
    return d


PAUSE, RESUME, RESET = 1, 2, 3  #: the learner's commands (``bvq_online_command``, LEARN frames)


@dataclass
class Online:
    """The learner an online-learning board runs, its parameters and its table at boot."""

    lp: fx.LearnParams
    learning: fx.Learning
    boot_q: tuple[int, ...] = ()  #: the start table, flat (what RESET goes back to)
    tp: wt.TrimParams | None = None  #: the wheel trim's, on a robot with encoders that learns it
    trim: wt.Trim = field(default_factory=wt.Trim)
    fp: sf.FloorParams | None = None  #: the Sharp floor's, on a board that learns it
    floor: sf.Floor | None = None

    @classmethod
    def start(cls, lp: fx.LearnParams, q8: Sequence[Sequence[int]], tp: wt.TrimParams | None = None,
              fp: sf.FloorParams | None = None) -> "Online":
        """The learner at boot: the int8 table times ``lp.init_k`` (zeros with 0), the seed, no
        trim, the floors at their start."""
        q = fx.start_table(lp, q8)
        return cls(lp, fx.Learning(list(q)), tuple(q), tp, wt.Trim(), fp, None if fp is None else sf.Floor.boot(fp))

    def read(self, adc_l: int, adc_r: int, deciding: bool) -> tuple[int, int]:
        """The codes the LUT and the memory stage read: the Sharp floor (:mod:`bvq.pipeline.sensor_floor`)
        learns from the raw ones (unless paused; ``deciding``: a decision tick) and takes each
        sensor's offset off."""
        fp, fl = self.fp, self.floor
        if fp is None:
            return adc_l, adc_r
        if not self.learning.paused:
            fl.see(fp, 0, adc_l, deciding)
            fl.see(fp, 1, adc_r, deciding)
        return fl.fix(fp, 0, adc_l), fl.fix(fp, 1, adc_r)

    def command(self, op: int) -> None:
        """PAUSE (greedy choices, no updates, the trim held), RESUME, or RESET to the boot state
        (the trim to zero, its window running on; the floors to their start); others: none."""
        if op == PAUSE:
            self.learning.paused = True
        elif op == RESUME:
            self.learning.paused = False
        elif op == RESET:
            vars(self.learning).update(vars(fx.Learning(list(self.boot_q))))
            w = self.trim
            w.t = w.cl = w.cr = w.ul = w.ur = 0
            if self.fp is not None:
                self.floor = sf.Floor.boot(self.fp)

    def drive(self, deciding: bool, enc: tuple[int, int], duties: tuple[int, int], stopped: bool) -> tuple[int, int]:
        """The wheel trim's part of a tick (:mod:`bvq.pipeline.trim`): on a decision tick the
        window closes (and, unless paused, the trim steps), then the duties driven, scaled."""
        if self.tp is None:
            return (0, 0) if stopped else duties
        w = self.trim
        if deciding:
            w.close(self.tp, enc[0], enc[1], not self.learning.paused)
        driven = (0, 0) if stopped else w.apply(*duties)
        w.drove(*driven)
        return driven


def floor_params(target) -> sf.FloorParams:
    """The Sharp floor's codes on ``target``'s ADC, its rails the guard's."""
    return sf.params(target, target.adc_max >> RAIL_SHIFT)


def goal_mm(last_d2: int) -> int:
    """The goal's distance the learner's reward takes, whole mm: ``min(65535, isqrt(d2))``."""
    return min(0xFFFF, fx.isqrt32(min(last_d2, 0xFFFFFFFF)))


def learn_hold(p: Pipeline, o: Online, h: Hold, state: int, last_d2: int, arrived: bool, arriving: bool) -> int:
    """The decision period with the learner choosing (see the module docstring); returns the
    action this tick drives. ``arriving``: the board arrived on this tick."""
    L, lp = o.learning, o.lp
    if arriving:
        L.decide(lp, state, goal_mm(last_d2), True)
    if h.left:
        h.left -= 1
    elif arrived:
        h.left = p.decision_ticks - 1
    else:
        h.action, h.left = L.decide(lp, state, goal_mm(last_d2), False), p.decision_ticks - 1
    return h.action


@dataclass
class Memory:
    """The memory stage's two counters, ticks left (0: nothing near lately)."""

    left: int = 0
    right: int = 0


def memory_update(p: Pipeline, m: Memory, adc_l: int, adc_r: int, bearing: int) -> int:
    """One tick of the memory stage (:func:`memory_count` on the LUT distances, then
    :func:`memory_flag`)."""
    memory_count(p, m, reference.adc_to_mm(p, adc_l), reference.adc_to_mm(p, adc_r, True))
    return memory_flag(p, m, bearing)


def memory_count(p: Pipeline, m: Memory, mm_l: int, mm_r: int) -> None:
    """Per side, a reading (LUT distance) nearer than ``near_mm`` sets the counter to ``hold``,
    else it counts down to 0 (nothing without a memory)."""
    f = p.memory
    if f is not None:
        m.left = f.hold if mm_l < f.near_mm else m.left - 1 if m.left else 0
        m.right = f.hold if mm_r < f.near_mm else m.right - 1 if m.right else 0


def memory_flag(p: Pipeline, m: Memory, bearing: int) -> int:
    """FLAG_BLOCKED when the goal lies on a side whose counter runs (0 < bearing < 32768: the
    left; above 32768: the right; dead ahead and behind: neither), else 0."""
    if p.memory is None:
        return 0
    blocked = (0 < bearing < 32768 and m.left) or (bearing > 32768 and m.right)
    return reference.FLAG_BLOCKED if blocked else 0


@dataclass
class BoardState:
    """Everything the board keeps from one tick to the next."""

    odo: Odometry
    guard: int = 0
    last_l: int = 0  #: the duties driven last tick (the open-loop odometry's input)
    last_r: int = 0
    held: Hold = field(default_factory=Hold)
    memory: Memory = field(default_factory=Memory)
    online: Online | None = None  #: the learner, on an online-learning board
    wheel: wd.WheelDir | None = None  #: a single-channel encoder's direction (OdoParams.wheel_k)

    @classmethod
    def start(cls, params: OdoParams, goal_mm: tuple[int, int], online: Online | None = None) -> "BoardState":
        s = cls(Odometry(params), online=online, wheel=wd.WheelDir(params.wheel_k) if params.wheel_k else None)
        s.odo.set_goal(*goal_mm)
        return s

    def reset(self, enc_l: int, enc_r: int) -> None:
        """``bvq_reset``: the pose to the start, the counters' baseline, everything else cleared
        (the goal stays)."""
        self.odo.reset(enc_l, enc_r)
        self.guard = self.last_l = self.last_r = 0
        self.held = Hold()
        self.memory = Memory()
        if self.wheel is not None:
            self.wheel.reset()
        if self.online is not None:
            self.online.learning.begin()
            self.online.trim.start(enc_l, enc_r)


class Sensed(NamedTuple):
    bearing: int  #: to the goal, binary angle, from the odometry
    fault: bool  #: the rail guard stops the motors
    arrived: bool
    blocked: int  #: the memory stage's flag bit (FLAG_BLOCKED or 0)
    arriving: bool = False  #: arrived on this tick (not at the last)
    enc: tuple[int, int] = (0, 0)  #: the encoder counts read this tick
    codes: tuple[int, int] = (0, 0)  #: the ADC codes the later stages read (the Sharp floor's, if learnt)


class TickOut(NamedTuple):
    decision: reference.Decision
    bearing: int
    fault: bool
    arrived: bool
    pose: tuple[int, int, int]  #: (x mm, y mm, heading binary angle), the board's estimate
    driven: tuple[int, int]  #: duties the motors got: the decision's, or (0, 0)
    memory: tuple[int, int]  #: the memory stage's counters after the tick


def sense(p: Pipeline, s: BoardState, adc_l: int, adc_r: int, enc_l: int, enc_r: int, flags: int = 0) -> Sensed:
    """The first half of a tick: odometry (held by a fitted bumper's flag), bearing, arrival, the
    learner's look at the contact flag, guard (on the raw codes), the Sharp floor, memory."""
    was = s.odo.arrived
    held = bool(flags & reference.FLAG_CONTACT)
    bearing, arrived = (s.odo.sense(s.last_l, s.last_r, held) if s.odo.p.open_loop
                        else s.odo.sense(enc_l, enc_r, held))
    if s.online is not None:
        s.online.learning.see(flags)
    s.guard = guard_update(p, s.guard, adc_l, adc_r)
    codes = (adc_l, adc_r) if s.online is None else s.online.read(adc_l, adc_r, not s.held.left and not arrived)
    blocked = memory_update(p, s.memory, codes[0], codes[1], bearing)
    return Sensed(bearing, s.guard >= FAULT_TICKS, arrived, blocked, arrived and not was, (enc_l, enc_r), codes)


def settle(p: Pipeline, s: BoardState, d: reference.Decision, sensed: Sensed) -> tuple[reference.Decision, tuple[int, int]]:
    """The second half: the decision under the period (the learner's, on a learning board),
    and the duties the motors get (remembered for the next open-loop step)."""
    stopped = sensed.fault or sensed.arrived
    if s.online is None:
        d = hold(p, s.held, d, sensed.bearing)
        driven = (0, 0) if stopped else (d.duty_left, d.duty_right)
    else:
        deciding = not s.held.left and not sensed.arrived
        a = learn_hold(p, s.online, s.held, d.state, s.odo.last_d2, sensed.arrived, sensed.arriving)
        left, right = reference.duty(p, a, d.mm_left, d.mm_right, sensed.bearing)
        d = d._replace(action=a, duty_left=left, duty_right=right)
        driven = s.online.drive(deciding, sensed.enc, (left, right), stopped)
    if p.target.forward_only:  # no direction pins: a negative duty drives its motor off
        driven = (max(0, driven[0]), max(0, driven[1]))
    s.last_l, s.last_r = driven
    if s.wheel is not None:
        s.wheel.drive(*driven)
    return d, driven


def tick(p: Pipeline, q: Sequence[Sequence], s: BoardState, adc_l: int, adc_r: int, enc_l: int, enc_r: int,
         flags: int) -> TickOut:
    """One whole tick, as the firmware runs it (the bearing hook left at its default)."""
    sensed = sense(p, s, adc_l, adc_r, enc_l, enc_r, flags)
    c_l, c_r = sensed.codes
    d = reference.decide(p, q, c_l, c_r, sensed.bearing, (flags & ~reference.FLAG_BLOCKED) | sensed.blocked)
    d, driven = settle(p, s, d, sensed)
    return TickOut(d, sensed.bearing, sensed.fault, sensed.arrived, s.odo.pose_mm, driven,
                   (s.memory.left, s.memory.right))

