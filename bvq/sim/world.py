"""The simulated world: a pymunk space with the maze, a differential-drive robot with two
Sharp IR sensors, and optional moving discs. One :class:`World` is one episode at a time.

The per-tick path (:meth:`World.step`) is kept to plain Python floats and a handful of pymunk
calls: no numpy on scalar paths, raycasts only when a sensor's sample-and-hold is due, random
numbers drawn in blocks from the world's one seeded generator.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from typing import NamedTuple

import numpy as np
import pymunk

try:  # pymunk's cffi bindings: the per-tick calls skip the Python wrappers (same C functions)
    from pymunk._chipmunk import ffi as _ffi
    from pymunk._chipmunk import lib as _lib

    _HAVE_CFFI = all(
        hasattr(_lib, f)
        for f in (
            "cpSpaceStep",
            "cpSpaceSegmentQueryFirst",
            "cpBodySetVelocity",
            "cpBodySetAngularVelocity",
            "cpBodyGetPosition",
            "cpBodyGetAngle",
        )
    )
except ImportError:  # pragma: no cover - other pymunk builds fall back to the public API
    _HAVE_CFFI = False

from bvq.boards import target_of
from bvq.errors import BvqError
from bvq.pipeline import reference, sharp
from bvq.pipeline.spec import Pipeline, build_pipeline
from bvq.sim.config import SimConfig, validate
from bvq.sim.maze import Layout, generate_layout

TAU = 2.0 * math.pi
BAM_PER_RAD = 65536.0 / TAU  #: binary angle units (uint16, 65536 = 360 deg) per radian

# pymunk collision types and ray-filter categories
CT_ROBOT, CT_STATIC, CT_MOVER = 1, 2, 3
CAT_ROBOT, CAT_STATIC, CAT_MOVER = 0b001, 0b010, 0b100
RAY_FILTER = pymunk.ShapeFilter(categories=CAT_ROBOT, mask=CAT_STATIC | CAT_MOVER)

MOVER_MASS_KG = 1000.0  #: movers barely yield to the 0.5 kg robot (a cart, a walking person)
WALL_THICKNESS_M = 0.2
COLLISION_SLOP_M = 0.001  #: pymunk's allowed overlap (its default 0.1 is meant for pixels)
GRAVITY = 9.81
_RNG_BLOCK = 1024
_LAYOUT_CACHE = 256


class Sensing(NamedTuple):
    """What the robot's microcontroller sees (plus the true ranges, for analysis)."""

    adc_left: int  #: held ADC code of the left sensor
    adc_right: int
    bearing: int  #: goal direction relative to the heading, uint16 binary angle (65536 = 360 deg, CCW +)
    flags: int  #: bit 0 (reference.FLAG_CONTACT): the body touches something (bumper)
    mm_left: int  #: reference.adc_to_mm of adc_left: the distance the controller believes
    mm_right: int
    range_left_m: float  #: true ray distance at the last sample (max_range_m when nothing hit)
    range_right_m: float
    contact: bool  #: the body touches an obstacle, a wall or a mover


class Tick(NamedTuple):
    new_collisions: int  #: contact events that began during this tick
    reached: bool  #: the robot centre is within the goal radius
    contact: bool  #: the body touches something after this tick


#: Tick(0, reached, contact) for the common no-new-contact case, indexed [reached][contact]
_QUIET_TICKS = ((Tick(0, False, False), Tick(0, False, True)), (Tick(0, True, False), Tick(0, True, True)))


class World:
    """A seeded, deterministic simulation of one robot in one layout."""

    def __init__(self, cfg: SimConfig, pipeline: Pipeline | None = None, record: bool = False, fast: bool = True):
        """``fast`` calls pymunk's C functions directly on the per-tick path (same functions the
        public wrappers call; the trajectory is byte-identical either way, see the tests)."""
        self.cfg = validate(cfg)
        self.fast = bool(fast and _HAVE_CFFI)
        if pipeline is None:
            pipeline = build_pipeline(target=target_of(cfg.sensor.target))
        elif pipeline.target.name != cfg.sensor.target:
            raise BvqError(
                f"pipeline target {pipeline.target.name!r} differs from config sensor.target {cfg.sensor.target!r}"
            )
        self.pipeline = pipeline
        #: reference.adc_to_mm for every ADC code, computed by the reference itself
        self.mm_table = tuple(reference.adc_to_mm(pipeline, c) for c in range(pipeline.target.adc_max + 1))
        self.record = record
        self.trajectory: list[tuple[float, float, float]] = []
        self._layouts: OrderedDict[int, Layout] = OrderedDict()
        self._mover_free: tuple[int, list] | None = None
        self._gen = 0
        r, s, d = cfg.robot, cfg.sensor, cfg.dynamic
        self._dt = cfg.dt_s
        self._alpha = 1.0 - math.exp(-cfg.dt_s / r.motor_tau_s)
        self._vmax = r.max_speed_mps
        self._wb = r.wheelbase_m
        self._debounce = int(round(cfg.contact_debounce_s / cfg.dt_s))
        self._sigma = s.noise_pct / 100.0
        self._period, self._jitter = s.update_period_s, s.update_jitter_s
        self._range = s.max_range_m
        self._adc = pipeline.target.adc_code
        tgt = pipeline.target
        self._adc_pow, self._adc_vref, self._adc_max = 1 << tgt.adc_bits, tgt.vref_mv, tgt.adc_max
        self._v_none = sharp.V_FLOOR
        # Sensor geometry in the body frame. Each ray starts where the beam line passes closest
        # to the body centre (inside the body, behind the sensor face by ``back``), so an
        # obstacle touching the rim is still hit; distances are measured from the face.
        self._rays = []
        for sign in (1.0, -1.0):  # left (+, CCW), right
            m = math.radians(sign * r.sensor_mount_deg)
            a = math.radians(sign * r.sensor_angle_deg)
            face = r.body_radius_m - r.sensor_inset_m
            fx, fy = face * math.cos(m), face * math.sin(m)
            dx, dy = math.cos(a), math.sin(a)
            back = max(0.0, fx * dx + fy * dy)
            self._rays.append((fx - dx * back, fy - dy * back, dx, dy, back, self._range + back))
        self._mover_r = d.diameter_m / 2.0
        self.layout: Layout | None = None

    # ------------------------------------------------------------------ episode set-up

    def _layout(self, layout_seed: int) -> Layout:
        lay = self._layouts.get(layout_seed)
        if lay is None:
            lay = generate_layout(self.cfg.maze, self.cfg.robot, np.random.default_rng(layout_seed))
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
        cfg = self.cfg
        self.seed = int(seed)
        self.layout_seed = int(seed if layout_seed is None else layout_seed)
        lay = self.layout = self._layout(self.layout_seed)
        self.rng = np.random.default_rng(self.seed)
        self._ui = self._ni = _RNG_BLOCK  # empty buffers: first draw fills them
        self._gen += 1
        gen = self._gen

        space = pymunk.Space()
        space.iterations = cfg.physics_iterations
        space.collision_slop = COLLISION_SLOP_M
        self.space = space
        w, h = lay.size
        t = WALL_THICKNESS_M
        statics = [
            (-t, -t, w + t, 0.0),
            (-t, h, w + t, h + t),
            (-t, 0.0, 0.0, h),
            (w, 0.0, w + t, h),
        ] + list(lay.rects)
        shapes = []
        for x0, y0, x1, y1 in statics:
            p = pymunk.Poly(space.static_body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
            p.friction = 1.0
            p.elasticity = 1.0
            p.collision_type = CT_STATIC
            p.filter = pymunk.ShapeFilter(categories=CAT_STATIC)
            shapes.append(p)
        space.add(*shapes)

        r = cfg.robot
        sx, sy, sth = lay.start
        pn, hn = cfg.start_pos_noise_m, cfg.start_heading_noise_rad
        sx += (2.0 * self._uniform() - 1.0) * pn
        sy += (2.0 * self._uniform() - 1.0) * pn
        sth += (2.0 * self._uniform() - 1.0) * hn
        body = pymunk.Body(r.mass_kg, pymunk.moment_for_circle(r.mass_kg, 0.0, r.body_radius_m))
        body.position = (sx, sy)
        body.angle = sth
        shape = pymunk.Circle(body, r.body_radius_m)
        shape.friction = r.slide_friction if cfg.contact == "slide" else r.stick_friction
        shape.elasticity = 0.0
        shape.collision_type = CT_ROBOT
        shape.filter = pymunk.ShapeFilter(categories=CAT_ROBOT)
        # The wheels drive the body through the floor: a kinematic "control" body carries the
        # commanded velocity and two velocity constraints (no position bias) pull the chassis
        # along with at most the traction force / torque, so contacts can stop or deflect it.
        ctrl = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        ctrl.position = (sx, sy)
        ctrl.angle = sth
        traction = r.ground_friction * r.mass_kg * GRAVITY
        pivot = pymunk.PivotJoint(ctrl, body, (0.0, 0.0), (0.0, 0.0))
        pivot.max_bias = 0.0
        pivot.max_force = traction
        gear = pymunk.GearJoint(ctrl, body, 0.0, 1.0)
        gear.max_bias = 0.0
        gear.max_force = traction * r.wheelbase_m / 2.0
        space.add(body, shape, ctrl, pivot, gear)
        self.body, self.shape, self._ctrl = body, shape, ctrl
        if self.fast:
            self._cp_space, self._cp_body, self._cp_ctrl = space._space, body._body, ctrl._body
            self._qinfo = _ffi.new("cpSegmentQueryInfo *")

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
        self.goal = lay.goal
        self._gx, self._gy = lay.goal
        self._goal_r2 = cfg.maze.goal_radius_m**2
        self.trajectory = [(sx, sy, sth)] if self.record else []

        self._setup_movers(gen)
        self._setup_handlers(gen)

        # sensors: both read once at power-up, then on their own jittered clocks
        self._adc_l, self._rng_l = self._sample(0)
        self._adc_r, self._rng_r = self._sample(1)
        self._next_l = self._uniform() * self._period
        self._next_r = self._uniform() * self._period
        self.reached = (sx - self._gx) ** 2 + (sy - self._gy) ** 2 <= self._goal_r2
        return self.sense()

    def _setup_movers(self, gen: int) -> None:
        d = self.cfg.dynamic
        self._movers: list[pymunk.Body] = []
        self._legs: list[int] = []
        self._mover_index: dict = {}
        self._bounced: set[int] = set()
        self.mover_bounces = 0  #: elastic bounces of movers off walls, obstacles and each other
        if d.count == 0:
            return
        lay = self.layout
        key = id(lay)
        if self._mover_free is None or self._mover_free[0] != key:
            free = lay.free_space(self._mover_r + 0.01)
            iy, ix = np.nonzero(free)
            res = lay.grid_res_m
            pts = list(zip(((ix + 0.5) * res).tolist(), ((iy + 0.5) * res).tolist()))
            self._mover_free = (key, pts, lay)
        pts = self._mover_free[1]
        if not pts:
            raise BvqError("config: dynamic: no free space for a moving disc in this layout")
        sx, sy, _ = lay.start
        gx, gy = lay.goal
        clear2 = d.spawn_clear_m**2
        sep2 = (2 * self._mover_r + 0.05) ** 2
        placed: list[tuple[float, float]] = []
        for _ in range(200 * d.count):
            if len(placed) == d.count:
                break
            px, py = pts[int(self._uniform() * len(pts))]
            if (px - sx) ** 2 + (py - sy) ** 2 < clear2 or (px - gx) ** 2 + (py - gy) ** 2 < clear2:
                continue
            if any((px - qx) ** 2 + (py - qy) ** 2 < sep2 for qx, qy in placed):
                continue
            placed.append((px, py))
        if len(placed) < d.count:
            raise BvqError(f"config: dynamic.count {d.count}: no room to place that many discs in this layout")
        for i, (px, py) in enumerate(placed):
            b = pymunk.Body(MOVER_MASS_KG, float("inf"))
            b.position = (px, py)
            c = pymunk.Circle(b, self._mover_r)
            c.friction = 0.0
            c.elasticity = 1.0
            c.collision_type = CT_MOVER
            c.filter = pymunk.ShapeFilter(categories=CAT_MOVER)
            self.space.add(b, c)
            self._movers.append(b)
            self._legs.append(0)
            self._mover_index[c] = i
            self._retarget(i, False)

    def _retarget(self, i: int, keep_heading: bool) -> None:
        """Random waypoint: head for a free point at constant speed. After a bounce, only a
        waypoint ahead of the reflected velocity is taken (8 draws), else the reflection stands."""
        b = self._movers[i]
        px, py = b.position
        pts = self._mover_free[1]
        speed = self.cfg.dynamic.speed_mps
        vx, vy = b.velocity
        for _ in range(8):
            wx, wy = pts[int(self._uniform() * len(pts))]
            dx, dy = wx - px, wy - py
            dist = math.hypot(dx, dy)
            if dist < 1e-6:
                continue
            if keep_heading and dx * vx + dy * vy <= 0.0:
                continue
            b.velocity = (speed * dx / dist, speed * dy / dist)
            self._legs[i] = max(1, int(math.ceil(dist / (speed * self._dt)))) if speed > 0 else 1 << 30
            return
        n = math.hypot(vx, vy)
        if n > 1e-9:
            b.velocity = (speed * vx / n, speed * vy / n)
        self._legs[i] = max(1, int(round(1.0 / self._dt)))

    def _setup_handlers(self, gen: int) -> None:
        space = self.space

        def robot_begin(arb, _space, _data):
            if gen != self._gen:
                return
            self._active += 1
            other = arb.shapes[1] if arb.shapes[0] is self.shape else arb.shapes[0]
            last = self._last_sep.get(other)
            if last is not None and self.steps - last <= self._debounce:
                return
            n = arb.normal
            vr = self.body.velocity
            vo = other.body.velocity
            self._new += 1
            self.impact_speeds.append(abs((vr.x - vo.x) * n.x + (vr.y - vo.y) * n.y))

        def robot_separate(arb, _space, _data):
            if gen != self._gen:
                return
            self._active -= 1
            other = arb.shapes[1] if arb.shapes[0] is self.shape else arb.shapes[0]
            self._last_sep[other] = self.steps

        def mover_wall(arb, _space, _data):
            # Elastic reflection done here, exactly, instead of by the solver (whose restitution
            # over several contact steps does not keep the speed): v' = v - 2 (v.n) n.
            arb.process_collision = False
            if gen != self._gen:
                return
            a, b = arb.shapes
            n = arb.normal  # points from shape a to shape b
            nx, ny = (n.x, n.y) if a.collision_type == CT_MOVER else (-n.x, -n.y)
            mover = a if a.collision_type == CT_MOVER else b
            body = mover.body
            vx, vy = body.velocity
            vn = vx * nx + vy * ny
            if vn > 0.0:  # moving into the surface
                body.velocity = (vx - 2.0 * vn * nx, vy - 2.0 * vn * ny)
                self.mover_bounces += 1
            self._bounced.add(self._mover_index[mover])

        def mover_mover(arb, _space, _data):
            # Equal masses, elastic: the discs swap their velocity components along the line of centres.
            arb.process_collision = False
            if gen != self._gen:
                return
            a, b = arb.shapes
            pa, pb = a.body.position, b.body.position
            dx, dy = pb.x - pa.x, pb.y - pa.y
            dist = math.hypot(dx, dy)
            if dist < 1e-12:
                return
            nx, ny = dx / dist, dy / dist
            va, vb = a.body.velocity, b.body.velocity
            rel = (va.x - vb.x) * nx + (va.y - vb.y) * ny
            if rel > 0.0:  # approaching
                a.body.velocity = (va.x - rel * nx, va.y - rel * ny)
                b.body.velocity = (vb.x + rel * nx, vb.y + rel * ny)
                self.mover_bounces += 1
            self._bounced.add(self._mover_index[a])
            self._bounced.add(self._mover_index[b])

        space.on_collision(CT_ROBOT, CT_STATIC, begin=robot_begin, separate=robot_separate)
        space.on_collision(CT_ROBOT, CT_MOVER, begin=robot_begin, separate=robot_separate)
        if self._movers:
            space.on_collision(CT_MOVER, CT_STATIC, begin=mover_wall)
            space.on_collision(CT_MOVER, CT_MOVER, begin=mover_mover)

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
        """One fresh reading of a sensor: (ADC code, true distance in m)."""
        fx, fy, dx, dy, back, L = self._rays[side]
        x, y, th = self._x, self._y, self._th
        c, s = math.cos(th), math.sin(th)
        ax = x + c * fx - s * fy
        ay = y + s * fx + c * fy
        bx = ax + (c * dx - s * dy) * L
        by = ay + (s * dx + c * dy) * L
        if self.fast:
            info = self._qinfo
            if _lib.cpSpaceSegmentQueryFirst(self._cp_space, (ax, ay), (bx, by), 0.0, RAY_FILTER, info) == _ffi.NULL:
                alpha = -1.0
            else:
                alpha = info.alpha
        else:
            hit = self.space.segment_query_first((ax, ay), (bx, by), 0.0, RAY_FILTER)
            alpha = -1.0 if hit is None else hit.alpha
        if alpha < 0.0:
            volts = self._v_none
            true_d = self._range
        else:
            d = alpha * L - back
            if d < 0.0:
                d = 0.0
            true_d = d
            if self._sigma:
                d *= 1.0 + self._sigma * self._normal()
                if d < 0.0:
                    d = 0.0
            volts = sharp.voltage(d * 100.0)
        # Target.adc_code, inlined with the same float operations in the same order
        code = int(volts * 1000.0 * self._adc_pow / self._adc_vref)
        return (0 if code < 0 else self._adc_max if code > self._adc_max else code), true_d

    def bearing(self) -> int:
        """Goal direction relative to the heading as a uint16 binary angle."""
        rel = math.atan2(self._gy - self._y, self._gx - self._x) - self._th
        return int(math.floor(rel * BAM_PER_RAD + 0.5)) & 0xFFFF

    def sense(self) -> Sensing:
        contact = self._active > 0
        mm = self.mm_table
        return Sensing(
            self._adc_l,
            self._adc_r,
            self.bearing(),
            reference.FLAG_CONTACT if contact else 0,
            mm[self._adc_l],
            mm[self._adc_r],
            self._rng_l,
            self._rng_r,
            contact,
        )

    # ------------------------------------------------------------------ the tick

    def step(self, left: float, right: float) -> Tick:
        """Advance one tick with wheel PWM fractions ``left``, ``right`` (clamped to [-1, 1])."""
        left = -1.0 if left < -1.0 else 1.0 if left > 1.0 else left
        right = -1.0 if right < -1.0 else 1.0 if right > 1.0 else right
        self._duty_l, self._duty_r = left, right
        a, vmax = self._alpha, self._vmax
        vl = self._vl = self._vl + (left * vmax - self._vl) * a
        vr = self._vr = self._vr + (right * vmax - self._vr) * a
        v = 0.5 * (vl + vr)
        th = self._th
        self._new = 0
        if self.fast:
            # No objects are added or removed during a step, so pymunk's post-step bookkeeping
            # around cpSpaceStep has nothing to do and is skipped.
            cp = self._cp_ctrl
            _lib.cpBodySetVelocity(cp, (v * math.cos(th), v * math.sin(th)))
            _lib.cpBodySetAngularVelocity(cp, (vr - vl) / self._wb)
            _lib.cpSpaceStep(self._cp_space, self._dt)
            pos = _lib.cpBodyGetPosition(self._cp_body)
            x, y = pos.x, pos.y
            th = self._th = _lib.cpBodyGetAngle(self._cp_body)
        else:
            ctrl = self._ctrl
            ctrl.velocity = (v * math.cos(th), v * math.sin(th))
            ctrl.angular_velocity = (vr - vl) / self._wb
            self.space.step(self._dt)
            x, y = self.body.position
            th = self._th = self.body.angle
        self.steps += 1
        t = self.time_s = self.steps * self._dt
        self.path_length += math.hypot(x - self._x, y - self._y)
        self._x, self._y = x, y
        if self.record:
            self.trajectory.append((x, y, th))
        if self._movers:
            self._move_movers()
        if t >= self._next_l:
            self._adc_l, self._rng_l = self._sample(0)
            self._next_l += self._period + (2.0 * self._uniform() - 1.0) * self._jitter
        if t >= self._next_r:
            self._adc_r, self._rng_r = self._sample(1)
            self._next_r += self._period + (2.0 * self._uniform() - 1.0) * self._jitter
        new = self._new
        reached = (x - self._gx) ** 2 + (y - self._gy) ** 2 <= self._goal_r2
        if reached:
            self.reached = True
        if new:
            self.collisions += new
            return Tick(new, reached, self._active > 0)
        return _QUIET_TICKS[reached][self._active > 0]  # shared immutable tuples: no allocation

    def _move_movers(self) -> None:
        bounced = self._bounced
        legs = self._legs
        for i in range(len(legs)):
            if i in bounced:
                self._retarget(i, True)
            else:
                legs[i] -= 1
                if legs[i] <= 0:
                    self._retarget(i, False)
        if bounced:
            bounced.clear()

    # ------------------------------------------------------------------ views for controllers

    @property
    def pose(self) -> tuple[float, float, float]:
        """(x, y, theta) with theta wrapped to [-pi, pi]."""
        return self._x, self._y, math.remainder(self._th, TAU)

    @property
    def velocity(self) -> tuple[float, float]:
        """(forward speed m/s, yaw rate rad/s) of the body after the last tick's contacts."""
        vx, vy = self.body.velocity
        return vx * math.cos(self._th) + vy * math.sin(self._th), self.body.angular_velocity

    @property
    def wheel_speeds(self) -> tuple[float, float]:
        """Commanded-and-filtered wheel rim speeds (m/s): the motor model's state (what the
        wheels would do on a free floor; against a wall the chassis lags behind)."""
        return self._vl, self._vr

    @property
    def wheel_duty(self) -> tuple[float, float]:
        """PWM fractions (left, right) the last tick was driven with, after clamping to [-1, 1]."""
        return self._duty_l, self._duty_r

    @property
    def wheel_omega(self) -> tuple[float, float]:
        """Each wheel's angular speed (rad/s) from the chassis' actual motion after the last tick
        (rolling without slip): near 0 while the robot pushes against a wall."""
        v, w = self.velocity
        half = 0.5 * self._wb * w
        inv = 1.0 / self.cfg.robot.wheel_radius_m
        return (v - half) * inv, (v + half) * inv

    @property
    def movers(self) -> list[tuple[float, float, float, float, float]]:
        """Moving discs as (x, y, vx, vy, radius)."""
        out = []
        for b in self._movers:
            (x, y), (vx, vy) = b.position, b.velocity
            out.append((x, y, vx, vy, self._mover_r))
        return out

    @property
    def contact(self) -> bool:
        return self._active > 0

    def sensor_rays(self) -> tuple[tuple[tuple[float, float], tuple[float, float]], ...]:
        """Body-frame ((x, y) of the sensor face, unit look direction (dx, dy)) of every ray, the
        left sensor's rays first, then the right's: for drawing beams (ranges start at the face)."""
        return tuple(((ox + dx * back, oy + dy * back), (dx, dy)) for ox, oy, dx, dy, back, _ in self._rays)
