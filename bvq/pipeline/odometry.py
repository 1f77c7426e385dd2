"""The board's odometry: its pose from wheel-encoder counts (or, with no encoders, from the duties
it drove), its bearing to the goal and its belief that it has arrived. Integer only.

One step per 20 ms tick, at the tick's start, from the wheel motion since the last one:
``dl, dr`` are the counts each wheel moved (the uint16 counters' difference as int16) or, open
loop, the signed duties driven during the last tick; each is clamped to ``+-dmax``. Then::

    d    = (dl * k_d + dr * k_dr + 2**(s_d - 1)) >> s_d    distance, mm Q8: k_d = round(m_l / 2 * 256 * 2**s_d)
    d    = (d * held_q8) >> 8                              only while the bumper is pressed (flags bit 0)
    dth  = (dr * k_tr - dl * k_t) * 2**s_t                 turn, 2**32 per revolution: k_t = round(m_l / wb * 2**(32 - s_t) / 2 pi)
    mid  = (th + (dth >> 1)) >> 16                     heading half way through, binary angle
    x   += (d * sin_q14(mid + 2**14) + 2**13) >> 14    mm Q8 (the cosine)
    y   += (d * sin_q14(mid) + 2**13) >> 14
    th   = (th + dth) mod 2**32

with ``m_l`` the millimetres one count (or one duty count for one tick) moves the left wheel
(``k_dr``, ``k_tr`` the same of the right wheel's ``m_r``: equal to ``k_d``, ``k_t`` unless the
profile's ``[odometry]`` gives the wheels different radii, and then ``d`` and ``dth`` are the
same integers as ``(dl + dr) * k_d`` and ``(dr - dl) * k_t``, which the C computes then), ``wb``
the track and ``held_q8`` the profile's ``bumper.odometry_share`` times 256 (256, no hold, without
a fitted bumper: while it is pressed the body is held, the wheels roll on, and their turn is
real); ``>>`` floors, as gcc's shift of a negative int32 does. The constants are fitted to 15
bits (``s_d`` as large, ``s_t`` as small as the larger wheel's allows), and ``d`` stays within int16, so every product is 16 x 16 -> 32 bits: one cheap multiply on an 8-bit AVR. The goal (gx, gy) is in
mm Q8 from the start pose; ``ex = (gx - x) >> 8``, ``ey = (gy - y) >> 8`` (whole mm, clamped to
+-32767), the bearing is ``atan2_bam(ey, ex) - (th >> 16)``, and the board has arrived once
``d2 = ex*ex + ey*ey <= stop_mm**2``, or ``d2 <= zone_mm**2`` and ``d2`` no smaller than at
the last tick (the goal's closest approach inside its zone, or a robot that stopped there: a BV
steering by a coarse bearing passes a goal rather than hitting a small circle); sticky until a
new goal. :mod:`bvq.codegen` prints these
numbers into ``bvq_policy.c``, whose ``bvq_odo_step``/``bvq_odo_goal`` are the C twins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from bvq.pipeline.actions import round_half_away
from bvq.pipeline.targets import TICK_HZ
from bvq.pipeline.trig import COORD_MAX, SIN_ALL, atan2_bam

TURN = 1 << 32  #: heading units per revolution
NO_D2 = 0xFFFFFFFF  #: "no distance yet" (the C's uint32 maximum): nothing is farther
INT32_MAX = (1 << 31) - 1
INT15 = (1 << 15) - 1
HELD_ALL = 256  #: held_q8 that keeps the whole step: no bumper fitted (a share's Q8 unit)


@dataclass(frozen=True, slots=True)
class OdoParams:
    """The integer constants of one robot's odometry (see the module docstring)."""

    k_d: int
    s_d: int
    k_t: int
    s_t: int
    dmax: int  #: clamp on one wheel's motion per tick, in counts (or duty counts)
    stop_mm: int  #: arrived within this many mm of the goal, by the board's own estimate
    open_loop: bool  #: no encoders: dl, dr are the last tick's duties
    zone_mm: int  #: ... or, inside this, as soon as the goal gets no nearer (its closest approach)
    k_dr: int  #: the right wheel's k_d (k_d itself is the left's)
    k_tr: int  #: the right wheel's k_t
    wheel_k: int = 0  #: a single-channel encoder's direction lag (bvq.pipeline.wheel_dir); 0: none
    held_q8: int = HELD_ALL  #: the distance kept, /256, while the bumper is pressed

    @property
    def holds(self) -> bool:
        """A pressed bumper changes the step (the C then reads the flag)."""
        return self.held_q8 != HELD_ALL

    @property
    def per_wheel(self) -> bool:
        """The wheels' constants differ (the C then multiplies each wheel by its own)."""
        return (self.k_dr, self.k_tr) != (self.k_d, self.k_t)

    @property
    def stop2(self) -> int:
        return self.stop_mm * self.stop_mm

    @property
    def zone2(self) -> int:
        return self.zone_mm * self.zone_mm


def params(mm_per_unit: float, wheelbase_mm: float, dmax: int, stop_mm: float, zone_mm: float,
           open_loop: bool, mm_per_unit_right: float | None = None) -> OdoParams:
    """Constants for a left wheel that moves ``mm_per_unit`` per count (or per duty count per
    tick) and a right one that moves ``mm_per_unit_right`` (default: the same); raises
    ValueError when a product could overflow 32 bits (the profile check names the key)."""
    if not 1 <= dmax <= 16383:
        raise ValueError(f"a wheel moves up to {dmax} units per tick: over the odometry's 16383")
    ml, mr = mm_per_unit, mm_per_unit if mm_per_unit_right is None else mm_per_unit_right
    big = max(ml, mr)
    s_d = 16  # the C's bvq_shr takes 1..16
    while s_d > 1 and round_half_away(big * 128 * (1 << s_d)) > INT15:
        s_d -= 1
    k_d, k_dr = (round_half_away(m * 128 * (1 << s_d)) for m in (ml, mr))
    s_t, turn = 0, big / wheelbase_mm * TURN / (2 * math.pi)
    while round_half_away(turn / (1 << s_t)) > INT15:
        s_t += 1
    k_t, k_tr = (round_half_away(m / wheelbase_mm * TURN / (2 * math.pi) / (1 << s_t)) for m in (ml, mr))
    d_max_q8 = (dmax * (k_d + k_dr) + (1 << (s_d - 1))) >> s_d
    if min(k_d, k_dr, k_t, k_tr) < 64 or d_max_q8 > INT15 or dmax * (k_t + k_tr) * (1 << s_t) > INT32_MAX:
        raise ValueError(f"{big:.4g} mm per unit over +-{dmax} per tick on a {wheelbase_mm:g} mm "
                         "wheelbase does not fit the odometry's 16- and 32-bit steps")
    return OdoParams(k_d, s_d, k_t, s_t, dmax, round_half_away(stop_mm), open_loop, round_half_away(zone_mm),
                     k_dr, k_tr)


def encoder_params(wheel_radius_mm: float, counts_per_rev: float, wheelbase_mm: float, max_speed_mps: float,
                   stop_mm: float, zone_mm: float, wheel_radius_right_mm: float | None = None) -> OdoParams:
    """Odometry from wheel encoders; the clamp is twice a full-speed tick's counts (plus one).
    ``wheel_radius_mm`` is the left wheel's, and the right one's too unless given."""
    m = 2 * math.pi * wheel_radius_mm / counts_per_rev
    right = wheel_radius_mm if wheel_radius_right_mm is None else wheel_radius_right_mm
    per_tick = max_speed_mps * 1000 / TICK_HZ / min(m, 2 * math.pi * right / counts_per_rev)
    return params(m, wheelbase_mm, int(math.ceil(2 * per_tick)) + 1, stop_mm, zone_mm, False,
                  None if right == wheel_radius_mm else 2 * math.pi * right / counts_per_rev)


def open_loop_params(pwm_max: int, wheelbase_mm: float, max_speed_mps: float, stop_mm: float,
                     zone_mm: float, scale_left: float = 1.0, scale_right: float = 1.0) -> OdoParams:
    """Dead reckoning from the duties: a duty count moves a wheel max_speed / pwm_max for one tick
    (times its ``scale``: a calibrated wheel's radius over the drive's)."""
    m = max_speed_mps * 1000 / TICK_HZ / pwm_max
    return params(m * scale_left, wheelbase_mm, pwm_max, stop_mm, zone_mm, True,
                  None if scale_right == scale_left else m * scale_right)


@dataclass(slots=True)
class Odometry:
    """The board's estimate, in the board's own units; ``reset`` puts it at the start pose."""

    p: OdoParams
    x: int = 0  #: mm Q8
    y: int = 0
    th: int = 0  #: 2**32 per revolution
    prev_l: int = 0  #: the encoder counters at the last step (uint16)
    prev_r: int = 0
    gx: int = 0  #: goal, mm Q8
    gy: int = 0
    arrived: bool = False
    last_d2: int = NO_D2  #: the goal's squared distance at the last check (mm^2)
    bearing: int = 0  #: to the goal at the last look, binary angle

    def reset(self, count_l: int = 0, count_r: int = 0) -> None:
        self.x = self.y = self.th = 0
        self.prev_l, self.prev_r = count_l & 0xFFFF, count_r & 0xFFFF
        self.arrived = False
        self.last_d2 = NO_D2

    def set_goal(self, gx_mm: int, gy_mm: int) -> None:
        """A new goal (whole mm from the start pose) clears the arrival."""
        self.gx, self.gy = clamp16(gx_mm) << 8, clamp16(gy_mm) << 8
        self.arrived = False
        self.last_d2 = NO_D2

    def step(self, a: int, b: int, held: bool = False) -> None:
        """One tick: ``a, b`` are the counters now (encoders) or the last tick's duties (open loop);
        ``held``: the bumper was pressed (flags bit 0 this tick)."""
        p = self.p
        if p.open_loop:
            dl, dr = a, b
        else:  # the counters' 16-bit differences, as int16 (the C's wrap)
            dl = ((a - self.prev_l + 0x8000) & 0xFFFF) - 0x8000
            dr = ((b - self.prev_r + 0x8000) & 0xFFFF) - 0x8000
            self.prev_l, self.prev_r = a & 0xFFFF, b & 0xFFFF
        lim = p.dmax
        dl = -lim if dl < -lim else lim if dl > lim else dl
        dr = -lim if dr < -lim else lim if dr > lim else dr
        d = (dl * p.k_d + dr * p.k_dr + (1 << (p.s_d - 1))) >> p.s_d
        if held:
            d = (d * p.held_q8) >> 8
        dth = (dr * p.k_tr - dl * p.k_t) << p.s_t
        th = self.th
        mid = ((th + (dth >> 1)) & 0xFFFFFFFF) >> 16
        self.x += (d * SIN_ALL[(mid + 16384) & 0xFFFF] + 8192) >> 14  # int32 in C: +-8 km, far beyond any arena
        self.y += (d * SIN_ALL[mid] + 8192) >> 14  # (SIN_ALL is trig.sin_q14's table)
        self.th = (th + dth) & 0xFFFFFFFF

    def look(self) -> tuple[int, bool]:
        """The bearing to the goal and the arrival, from one goal offset (``bvq_sense``'s order:
        after the step); the bearing is kept in :attr:`bearing` until the next look."""
        ex, ey = (self.gx - self.x) >> 8, (self.gy - self.y) >> 8
        ex = -COORD_MAX if ex < -COORD_MAX else COORD_MAX if ex > COORD_MAX else ex
        ey = -COORD_MAX if ey < -COORD_MAX else COORD_MAX if ey > COORD_MAX else ey
        d2 = ex * ex + ey * ey
        p = self.p
        if d2 <= p.stop_mm * p.stop_mm or (d2 <= p.zone_mm * p.zone_mm and d2 >= self.last_d2):
            self.arrived = True
        self.last_d2 = d2
        b = self.bearing = (atan2_bam(ey, ex) - (self.th >> 16)) & 0xFFFF
        return b, self.arrived

    def sense(self, a: int, b: int, held: bool = False) -> tuple[int, bool]:
        """One tick's odometry, whole: :meth:`step`, then :meth:`look`."""
        self.step(a, b, held)
        return self.look()

    @property
    def pose_mm(self) -> tuple[int, int, int]:
        """(x mm, y mm, heading binary angle), as telemetry reports them."""
        return clamp16(self.x >> 8), clamp16(self.y >> 8), self.th >> 16


def clamp16(v: int) -> int:
    return -COORD_MAX if v < -COORD_MAX else COORD_MAX if v > COORD_MAX else v
