"""The board's wheel trim: a per-side duty scale learned from its own encoders, defined once in
integer Python (its C twin, ``bvq_trim_*`` in the generated firmware, must match it bit for bit).

Why: the errors that cost the frozen table most are motors 10-15 % apart (docs/online.md): the
robot curves on equal duties, and no choice between the table's actions straightens it. The
encoders see it directly: counts per unit of duty differ between the wheels.

**Trim** ``t`` (int16, units of 1/1024, ``-limit .. +limit``): ``t > 0`` slows the left wheel,
``t < 0`` the right one. Every tick the duties the decision gives are scaled before the motors
get them (``>>`` arithmetic, rounding down)::

    left  = (left  * (1024 - max(t, 0)) + 512) >> 10
    right = (right * (1024 + min(t, 0)) + 512) >> 10

**Window**: the ticks from one decision tick to the next. The duties driven (after the trim, 0
on a fault or after arrival) are summed per side (int16); on the next decision tick, before its
duties are scaled, the window closes with the encoder counts that tick reads: ``c = (count -
count at the window's start)`` as int16, per side. A window counts only if ``c`` and the duty sum
``u`` are > 0 on both sides (both wheels drove forward); then, per side, its values
``min(4095, c >> count_shift)`` and ``min(4095, u >> duty_shift)`` enter leaky sums (uint16)::

    S += v - (S >> leak)                         S: cl, cr (counts), ul, ur (duties)

and the trim steps once toward equal speeds per duty (``e`` in int32)::

    lr = (cl * ur) >> 12;   rl = (cr * ul) >> 12
    e  = lr * (1024 - max(t, 0)) - rl * (1024 - max(-t, 0))
    t  = clamp(t + step if e > 0 else t - step if e < 0 else t, -limit, limit)

``cl * ur / (cr * ul)`` is the left wheel's speed per duty over the right's, measured on the
duties driven, so the trim does not feed back into what it measures: it walks, ``step`` a
window, to the fixed point where the two scaled wheels match, and stays within a step of it.
The window starts again from this tick's counts whether it counted or not.
"""

from __future__ import annotations

from dataclasses import dataclass

from bvq.errors import BvqError

ONE = 1024  #: the trim's unit: 1/1024 of a duty
VMAX = 4095  #: a window's value is clipped here, so that a leaky sum fits in uint16
LEAK = 4  #: leaky sums of 16 windows (3.2 s at the shipped 10-tick decision)
STEP = 1  #: the trim's move per window
LIMIT = 256  #: 25 % at most: a motor further off than that is a broken one


@dataclass(frozen=True)
class TrimParams:
    """Every integer the trim uses; :func:`params` derives the shifts from the robot."""

    count_shift: int  #: a window's counts >> this (at most VMAX at 1.5 times full speed)
    duty_shift: int  #: a window's duty sum >> this (at most VMAX at full duty)
    leak: int = LEAK  #: at most 4, so that 2**leak * VMAX fits a uint16 sum (the export checks)
    step: int = STEP
    limit: int = LIMIT


def _shift_for(most: float) -> int:
    s = 0
    while (int(most) >> s) > VMAX:
        s += 1
    return s


def params(decision_ticks: int, pwm_max: int, counts_per_tick_max: float) -> TrimParams:
    """The shifts for a robot whose wheels turn at most ``counts_per_tick_max`` encoder counts a
    tick at full duty (times 1.5: a motor can be that much stronger than its profile)."""
    if decision_ticks * pwm_max > 32767:
        raise BvqError(f"wheel trim: a window's duty sum ({decision_ticks} ticks x {pwm_max}) must fit in int16")
    if counts_per_tick_max * decision_ticks * 1.5 > 32767:
        raise BvqError("wheel trim: a window's encoder counts must fit in int16: decide more often")
    return TrimParams(_shift_for(counts_per_tick_max * decision_ticks * 1.5), _shift_for(decision_ticks * pwm_max))


def s16(v: int) -> int:
    """The low 16 bits as a signed int16 (a counter difference that wrapped)."""
    v &= 0xFFFF
    return v - 0x10000 if v & 0x8000 else v


@dataclass
class Trim:
    """The trim's state on the board (reset to zero at boot, kept across episodes)."""

    t: int = 0
    cl: int = 0  #: leaky sums, uint16
    cr: int = 0
    ul: int = 0
    ur: int = 0
    at_l: int = 0  #: the encoder counts at the window's start, uint16
    at_r: int = 0
    sum_l: int = 0  #: the duties driven this window, int16
    sum_r: int = 0

    def apply(self, left: int, right: int) -> tuple[int, int]:
        """The duties the motors get for the decision's ``left``, ``right``."""
        t = self.t
        return (left * (ONE - max(t, 0)) + 512) >> 10, (right * (ONE + min(t, 0)) + 512) >> 10

    def drove(self, left: int, right: int) -> None:
        """Every tick: the duties driven enter the window."""
        self.sum_l = s16(self.sum_l + left)
        self.sum_r = s16(self.sum_r + right)

    def start(self, count_l: int, count_r: int) -> None:
        """A window begins at these counts (``bvq_reset``, and every window's close)."""
        self.at_l, self.at_r = count_l & 0xFFFF, count_r & 0xFFFF
        self.sum_l = self.sum_r = 0

    def close(self, p: TrimParams, count_l: int, count_r: int, learn: bool = True) -> None:
        """A decision tick: the window closes (the module docstring's rule; nothing is learned
        from it unless ``learn``) and the next begins."""
        c_l, c_r = s16(count_l - self.at_l), s16(count_r - self.at_r)
        if learn and c_l > 0 and c_r > 0 and self.sum_l > 0 and self.sum_r > 0:
            self.cl = _leak(self.cl, min(VMAX, c_l >> p.count_shift), p.leak)
            self.cr = _leak(self.cr, min(VMAX, c_r >> p.count_shift), p.leak)
            self.ul = _leak(self.ul, min(VMAX, self.sum_l >> p.duty_shift), p.leak)
            self.ur = _leak(self.ur, min(VMAX, self.sum_r >> p.duty_shift), p.leak)
            self.t = step(p, self.t, self.cl, self.cr, self.ul, self.ur)
        self.start(count_l, count_r)


def learned_t(online: dict) -> int:
    """The trim a learned policy file records (``training.online.trim.t``), 0 if none."""
    return int((online.get("trim") or {}).get("t", 0))


def _leak(s: int, v: int, leak: int) -> int:
    return (s + v - (s >> leak)) & 0xFFFF


def step(p: TrimParams, t: int, cl: int, cr: int, ul: int, ur: int) -> int:
    """The trim after one counted window, from the leaky sums."""
    lr, rl = (cl * ur) >> 12, (cr * ul) >> 12
    e = lr * (ONE - max(t, 0)) - rl * (ONE - max(-t, 0))
    t += p.step if e > 0 else -p.step if e < 0 else 0
    return max(-p.limit, min(p.limit, t))
