"""The simulated world: a pymunk space with the maze, a differential-drive robot (its robot
profile: body, drive, two Sharp IR sensors, encoders, board) and optional moving discs. One
:class:`World` is one episode at a time.

The per-tick path (:meth:`World.step`) is kept to plain Python floats and a handful of pymunk
calls: no numpy on scalar paths, raycasts only when a sensor's sample-and-hold is due, random
numbers drawn in blocks from the world's one seeded generator. The Sharps' readings are
:mod:`bvq.sim.sampling`'s, the world's read-only views :mod:`bvq.sim.world_views`'.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from typing import NamedTuple

import numpy as np

from bvq.boards import target_of
from bvq.errors import BvqError
from bvq.pipeline import reference
from bvq.pipeline.spec import Pipeline, build_pipeline
from bvq.robot import DEFAULT as DEFAULT_ROBOT
from bvq.robot import RobotProfile
from bvq.robot.curve import unit_pipeline
from bvq.sim.board import BoardEstimate
from bvq.sim.chipmunk import HAVE_CFFI, lib
from bvq.sim.config import SimConfig, check_robot_fits, validate
from bvq.sim.maze import Layout, generate_layout
from bvq.sim.movers import CT_MOVER, CT_STATIC, Movers
from bvq.sim.sampling import SharpSampler
from bvq.sim.space import CT_ROBOT, arena, ray_filter, robot_body
from bvq.sim.world_views import WorldViews

TAU = 2.0 * math.pi
BAM_PER_RAD = 65536.0 / TAU  #: binary angle units (uint16, 65536 = 360 deg) per radian

_RNG_BLOCK = 1024
_LAYOUT_CACHE = 256


class Sensing(NamedTuple):
    """What the robot's microcontroller sees (plus the true ranges, for analysis)."""

    adc_left: int  #: held ADC code of the left sensor
    adc_right: int
    bearing: int  #: goal direction relative to the heading, uint16 binary angle (65536 = 360 deg, CCW +):
    #: the board's odometric estimate (``cfg.bearing = "odometry"``) or the true one
    flags: int  #: bit 0 (reference.FLAG_CONTACT): the body touches something (bumper)
    mm_left: int  #: reference.adc_to_mm of adc_left: the distance the controller believes
    mm_right: int
    range_left_m: float  #: true distance at the last sample, nearest ray (max_range_m when nothing hit)
    range_right_m: float
    contact: bool  #: the body touches an obstacle, a wall or a mover
    enc_left: int = 0  #: the left wheel-encoder counter (uint16), what a board reads
    enc_right: int = 0


class Tick(NamedTuple):
    new_collisions: int  #: contact events that began during this tick
    reached: bool  #: the robot has arrived: it stops (by its odometry, or truly, see ``cfg.bearing``)
    contact: bool  #: the body touches something after this tick


#: Tick(0, reached, contact) for the common no-new-contact case, indexed [reached][contact]
_QUIET_TICKS = ((Tick(0, False, False), Tick(0, False, True)), (Tick(0, True, False), Tick(0, True, True)))


def _adc(t) -> tuple[int, int, int]:
    """The numbers of a board that a pipeline depends on (the Mega's and the Uno's are equal)."""
    return t.adc_bits, t.vref_mv, t.pwm_max


class World(WorldViews):
    """A seeded, deterministic simulation of one robot in one layout (its read-only views:
    :class:`~bvq.sim.world_views.WorldViews`)."""

    def __init__(self, cfg: SimConfig, pipeline: Pipeline | None = None, record: bool = False, fast: bool = True,
                 robot: RobotProfile = DEFAULT_ROBOT):
        """``fast`` calls pymunk's C functions directly on the per-tick path (same functions the
        public wrappers call; the trajectory is byte-identical either way, see the tests)."""
        self.cfg = validate(cfg)
        self.robot = robot
        check_robot_fits(cfg, robot)
        self.fast = bool(fast and HAVE_CFFI)
        target = target_of(robot.board.name)
        if pipeline is None:
            pipeline = build_pipeline(target=target)
        elif _adc(pipeline.target) != _adc(target):
            raise BvqError(f"the pipeline's ADC/PWM ({pipeline.target.name}) is not the robot's board's ({robot.board.name})")
        pipeline = self.pipeline = unit_pipeline(pipeline, robot)  # each Sharp through its profile curve's LUT
        codes = range(pipeline.target.adc_max + 1)
        #: reference.adc_to_mm for every ADC code, computed by the reference itself (the left Sharp's;
        #: mm_table_right is the right one's, the same table unless the profile gives them curves)
        self.mm_table = tuple(reference.adc_to_mm(pipeline, c) for c in codes)
        self.mm_table_right = tuple(reference.adc_to_mm(pipeline, c, True) for c in codes) if pipeline.lut_right \
            else self.mm_table
        self.record = record
        self.trajectory: list[tuple[float, float, float]] = []
        self._layouts: OrderedDict[int, Layout] = OrderedDict()
        self._gen = 0
        s, drive = cfg.sensor, robot.drive
        self._dt = cfg.dt_s
        #: ticks before an episode is truncated: the cap in travel for a robot slower than cap_speed_mps
        self.max_steps = max(cfg.max_steps, math.ceil(round(cfg.max_steps * cfg.cap_speed_mps / drive.max_speed_mps, 6)))
        self._alpha = 1.0 - math.exp(-cfg.dt_s / drive.motor_tau_s)
        real = cfg.reality  # the simulated robot's own motors and sensors (the board assumes the profile)
        self._vmax_l = drive.max_speed_mps * real.motor_gain_left
        self._vmax_r = drive.max_speed_mps * real.motor_gain_right
        self._wheelbase_m = robot.wheelbase_m * (1.0 + real.track_scale)  # the true track (x 1.0 is exact)
        self._debounce = int(round(cfg.contact_debounce_s / cfg.dt_s))
        self._period, self._jitter = s.update_period_s, s.update_jitter_s
        self._sharps = SharpSampler(cfg, robot, pipeline.target, self.fast)
        self._movers = Movers(cfg.dynamic, cfg.dt_s)
        self._true_bearing = cfg.bearing == "true"
        self._stop_r2 = (robot.goal.stop_mm / 1000.0) ** 2
        self._goal_r2 = (robot.goal.radius_mm / 1000.0) ** 2
        self.board = BoardEstimate(robot, cfg.reality, pipeline)
        self._reverse = 0.0 if target.forward_only else -1.0  # a forward-only drive (the ATtiny85) stops a wheel
        self._memory = pipeline.memory is not None
        self.layout: Layout | None = None

    # ------------------------------------------------------------------ episode set-up

    def _layout(self, layout_seed: int) -> Layout:
        lay = self._layouts.get(layout_seed)
        if lay is None:
            lay = generate_layout(self.cfg.maze, self.robot.radius_m, np.random.default_rng(layout_seed))
            self._layouts[layout_seed] = lay
            if len(self._layouts) > _LAYOUT_CACHE:
                self._layouts.popitem(last=False)
        else:
            self._layouts.move_to_end(layout_seed)
        return lay

    def _uniform(self) -> float:
        i = self._ui
        if i >= _RNG_BLOCK:
            self._ubuf = self.rng.random(_RNG_BLOCK).tolist()
            i = 0
        self._ui = i + 1
        return self._ubuf[i]

    def _normal(self) -> float:
        i = self._ni
        if i >= _RNG_BLOCK:
            self._nbuf = self.rng.standard_normal(_RNG_BLOCK).tolist()
            i = 0
        self._ni = i + 1
        return self._nbuf[i]

    def reset(self, seed: int, layout_seed: int | None = None) -> Sensing:
        """Start an episode: layout from ``layout_seed`` (default ``seed``), everything else
        (start jitter, sensor phase and noise, movers) from ``seed``."""
        self.layout_seed = int(seed if layout_seed is None else layout_seed)
        lay = self._layout(self.layout_seed)
        self.join(arena(self.cfg, lay), lay, seed, lay.start, lay.goal)
        self.start_movers()
        self._setup_handlers(self._gen)
        return self.power_up()

    def join(self, space, lay: Layout, seed: int, start: tuple[float, float, float], goal: tuple[float, float],
             stream: int = 0, group: int = 0) -> None:
        """Put this robot into a fresh episode's ``space`` at ``start`` (jittered from ``seed``)
        heading for ``goal``: :meth:`reset`'s first part, and how :mod:`bvq.sim.arena` puts several
        robots into one space. ``stream`` k > 0 draws from ``default_rng((seed, k))`` instead of
        ``default_rng(seed)``; ``group`` > 0 puts the body in that pymunk shape-filter group, so its
        rays skip only its own body and see the other robots'."""
        cfg = self.cfg
        self.seed = int(seed)
        self.layout = lay
        self.rng = np.random.default_rng((self.seed, stream) if stream else self.seed)
        self._ui = self._ni = _RNG_BLOCK  # empty buffers: first draw fills them
        self._gen += 1
        self.space = space
        sx, sy, sth = start
        pn, hn = cfg.start_pos_noise_m, cfg.start_heading_noise_rad
        sx += (2.0 * self._uniform() - 1.0) * pn
        sy += (2.0 * self._uniform() - 1.0) * pn
        sth += (2.0 * self._uniform() - 1.0) * hn
        body, shape, ctrl = robot_body(space, cfg, self.robot, (sx, sy, sth), group)
        self.body, self.shape, self._ctrl = body, shape, ctrl
        self._sharps.bind(space, ray_filter(group))
        if self.fast:
            self._cp_space, self._cp_body, self._cp_ctrl = space._space, body._body, ctrl._body

        # episode state
        self.steps = 0
        self.time_s = 0.0
        self.collisions = 0
        self.impact_speeds: list[float] = []
        self.path_length = 0.0
        self.reached = False
        self._vl = self._vr = 0.0
        self._duty_l = self._duty_r = 0.0
        self._x, self._y, self._th = sx, sy, sth
        self._new = 0
        self._active = 0
        self._last_sep: dict = {}
        self.goal = goal
        self._gx, self._gy = goal
        self.trajectory = [(sx, sy, sth)] if self.record else []
        self._start = (sx, sy, sth)
        self.board.reset(self._start, goal)

    def start_movers(self) -> None:
        """Place the config's moving discs in this robot's space, drawn from its generator."""
        gen = self._gen
        self._movers.reset(self.space, self.layout, self._uniform, lambda: gen == self._gen)

    def power_up(self) -> Sensing:
        """Both sensors read once (every body of the episode in place), then on their own
        jittered clocks; the arrival judged at the start. Ends :meth:`reset` and :meth:`join`."""
        self._adc_l, self._rng_l = self._sample(0)
        self._adc_r, self._rng_r = self._sample(1)
        if self._memory:
            self.board.remember(self.mm_table[self._adc_l], self.mm_table_right[self._adc_r])
        self._next_l = self._uniform() * self._period
        self._next_r = self._uniform() * self._period
        self.success = False
        self._last_d2 = math.inf
        self._arrive()
        return self.sense()

    def contact_begin(self, arb) -> bool:
        """A pymunk ``begin`` between this robot's body and another shape: True when it is a new
        contact event (not chatter within the debounce time of the last one with that shape)."""
        self._active += 1
        other = arb.shapes[1] if arb.shapes[0] is self.shape else arb.shapes[0]
        last = self._last_sep.get(other)
        if last is not None and self.steps - last <= self._debounce:
            return False
        n = arb.normal
        vr = self.body.velocity
        vo = other.body.velocity
        self._new += 1
        self.impact_speeds.append(abs((vr.x - vo.x) * n.x + (vr.y - vo.y) * n.y))
        return True

    def contact_end(self, arb) -> None:
        """A pymunk ``separate`` of this robot's body from another shape."""
        self._active -= 1
        other = arb.shapes[1] if arb.shapes[0] is self.shape else arb.shapes[0]
        self._last_sep[other] = self.steps

    def _setup_handlers(self, gen: int) -> None:
        def robot_begin(arb, _space, _data):
            if gen == self._gen:
                self.contact_begin(arb)

        def robot_separate(arb, _space, _data):
            if gen == self._gen:
                self.contact_end(arb)

        self.space.on_collision(CT_ROBOT, CT_STATIC, begin=robot_begin, separate=robot_separate)
        self.space.on_collision(CT_ROBOT, CT_MOVER, begin=robot_begin, separate=robot_separate)

    def place(self, x: float, y: float, theta: float) -> Sensing:
        """Teleport the robot (at rest) and take a fresh reading of both sensors: for tests,
        calibration sweeps and scripted starts. Counters and clocks are left alone."""
        for b in (self.body, self._ctrl):
            b.position = (x, y)
            b.angle = theta
            b.velocity = (0.0, 0.0)
            b.angular_velocity = 0.0
        self._vl = self._vr = 0.0
        self._x, self._y, self._th = x, y, theta
        self.space.reindex_shapes_for_body(self.body)
        self._adc_l, self._rng_l = self._sample(0)
        self._adc_r, self._rng_r = self._sample(1)
        return self.sense()

    # ------------------------------------------------------------------ sensing

    def _sample(self, side: int) -> tuple[int, float]:
        """One fresh reading of a sensor: (ADC code, true distance in m of its nearest ray)."""
        return self._sharps.sample(side, self._x, self._y, self._th, self._normal)

    def true_bearing(self) -> int:
        """The true goal direction relative to the heading as a uint16 binary angle."""
        rel = math.atan2(self._gy - self._y, self._gx - self._x) - self._th
        return int(math.floor(rel * BAM_PER_RAD + 0.5)) & 0xFFFF

    def _arrive(self) -> bool:
        """Has the robot arrived (sticky)? The board's rule (:mod:`bvq.pipeline.odometry`: within
        the stop radius, or at the closest approach inside the zone) on its own estimate, or on
        the truth with ``bearing = "true"``. Judged at that moment: a stop in the zone is a success."""
        if not self.reached:
            d2 = (self._x - self._gx) ** 2 + (self._y - self._gy) ** 2
            if self._true_bearing:
                self.reached = d2 <= self._stop_r2 or (d2 <= self._goal_r2 and d2 >= self._last_d2)
                self._last_d2 = d2
            else:
                self.reached = self.board.odo.arrived
            if self.reached:
                self.success = d2 <= self._goal_r2
        return self.reached

    def sense(self) -> Sensing:
        """What the controller reads this tick; flags carry the contact and, with a memory
        encoder, the board's memory bit for this bearing."""
        contact = self._active > 0
        mm = self.mm_table
        bearing = self.true_bearing() if self._true_bearing else self.board.odo.bearing
        flags = reference.FLAG_CONTACT if contact else 0
        if self._memory:
            flags |= self.board.blocked(bearing)
        return Sensing(
            self._adc_l,
            self._adc_r,
            bearing,
            flags,
            mm[self._adc_l],
            self.mm_table_right[self._adc_r],
            self._rng_l,
            self._rng_r,
            contact,
            self.board.count_l,
            self.board.count_r,
        )

    # ------------------------------------------------------------------ the tick

    def step(self, left: float, right: float) -> Tick:
        """Advance one tick with wheel PWM fractions ``left``, ``right`` (clamped to [-1, 1], or
        [0, 1] on a forward-only board)."""
        self.drive(left, right)
        self.step_space()
        return self.settle()

    def drive(self, left: float, right: float) -> None:
        """A tick's first part: the motors follow the duties and the wheels pull on the chassis."""
        lo = self._reverse
        left = lo if left < lo else 1.0 if left > 1.0 else left
        right = lo if right < lo else 1.0 if right > 1.0 else right
        self._duty_l, self._duty_r = left, right
        a = self._alpha
        vl = self._vl = self._vl + (left * self._vmax_l - self._vl) * a
        vr = self._vr = self._vr + (right * self._vmax_r - self._vr) * a
        v = 0.5 * (vl + vr)
        th = self._th
        self._new = 0
        if self.fast:
            cp = self._cp_ctrl
            lib.cpBodySetVelocity(cp, (v * math.cos(th), v * math.sin(th)))
            lib.cpBodySetAngularVelocity(cp, (vr - vl) / self._wheelbase_m)
        else:
            ctrl = self._ctrl
            ctrl.velocity = (v * math.cos(th), v * math.sin(th))
            ctrl.angular_velocity = (vr - vl) / self._wheelbase_m

    def step_space(self) -> None:
        """The physics of one tick, for every body in this robot's space."""
        if self.fast:
            # No objects are added or removed during a step, so pymunk's post-step bookkeeping
            # around cpSpaceStep has nothing to do and is skipped.
            lib.cpSpaceStep(self._cp_space, self._dt)
        else:
            self.space.step(self._dt)

    def settle(self) -> Tick:
        """A tick's last part, after the physics: pose, path, movers, encoders and odometry, the
        sensors whose sample is due, the memory stage and the arrival."""
        if self.fast:
            pos = lib.cpBodyGetPosition(self._cp_body)
            x, y = pos.x, pos.y
            th = self._th = lib.cpBodyGetAngle(self._cp_body)
        else:
            x, y = self.body.position
            th = self._th = self.body.angle
        self.steps += 1
        t = self.time_s = self.steps * self._dt
        self.path_length += math.hypot(x - self._x, y - self._y)
        self._x, self._y = x, y
        if self.record:
            self.trajectory.append((x, y, th))
        if self._movers.bodies:
            self._movers.move()
        self.board.tick(self._vl, self._vr, self._duty_l, self._duty_r, self._dt, self._active > 0)
        if t >= self._next_l:
            self._adc_l, self._rng_l = self._sample(0)
            self._next_l += self._period + (2.0 * self._uniform() - 1.0) * self._jitter
        if t >= self._next_r:
            self._adc_r, self._rng_r = self._sample(1)
            self._next_r += self._period + (2.0 * self._uniform() - 1.0) * self._jitter
        if self._memory:  # the board's memory stage, on the codes the next decision reads
            self.board.remember(self.mm_table[self._adc_l], self.mm_table_right[self._adc_r])
        new = self._new
        reached = self.reached or self._arrive()
        if new:
            self.collisions += new
            return Tick(new, reached, self._active > 0)
        return _QUIET_TICKS[reached][self._active > 0]  # shared immutable tuples: no allocation
