"""The robot profile: one description of the user's robot that the simulator, the trainer, the
evaluation, the export and firmware in the loop all read.

Every default is here and only here (``bvq robot init`` writes them out, commented). A policy
file records the profile it was trained with and its geometry hash; ``bvq export`` takes pins,
wheelbase, encoder constants and goal from the profile and refuses a policy whose geometry
differs. The simulator's world (maze, movers, noise, floor) is not the robot's and stays in
:mod:`bvq.sim.config`.

Conventions: millimetres and degrees; angles counter-clockwise from the nose (left positive);
the goal in the frame of the start pose (x ahead, y to the left).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field, replace
from typing import Mapping

from bvq.boards import DEFAULT_BOARD, BoardOptions, get_board
from bvq.errors import BvqError
from bvq.pipeline import trim, wheel_dir
from bvq.pipeline.actions import round_half_away
from bvq.robot import curve
from bvq.pipeline.odometry import HELD_ALL, OdoParams, encoder_params, open_loop_params
from bvq.pipeline.trim import TrimParams
from bvq.settings import check_ranges, setting, to_dict

WHERE = "robot profile"
#: the firmware keeps goal coordinates in int16 millimetres
COORD_LIMIT_MM = 32_767
#: counts one wheel may move in one 20 ms tick at full speed (keeps the odometry's products in 32 bits)
MAX_COUNTS_PER_TICK = 500


@dataclass(frozen=True)
class Body:
    """The chassis: a round body (a round BV turns in place without snagging)."""

    radius_mm: float = setting(90.0, lo=20, hi=1000, unit="mm")
    """18 cm across: 12 cm wheels need a chassis about this wide (our choice; the paper gives none)."""
    mass_kg: float = setting(0.5, lo=0.01, hi=50, unit="kg")
    """The paper's 0.5 kg."""


@dataclass(frozen=True)
class Drive:
    """Two driven wheels and their motors."""

    wheelbase_mm: float = setting(150.0, lo=20, hi=2000, unit="mm")
    """Distance between the two wheels' contact points: measure it, docs/robot.md."""
    wheel_radius_mm: float = setting(60.0, lo=5, hi=500, unit="mm")
    """The paper's 6 cm wheels."""
    max_speed_mps: float = setting(0.3, lo=0.01, hi=5, unit="m/s")
    """Rim speed at full duty (the paper's maximum linear speed)."""
    motor_tau_s: float = setting(0.1, lo=0.001, hi=10, unit="s")
    """First-order time constant of a wheel's speed after a duty step (a small gearmotor)."""
    driver: str = setting("tb6612", choices=("tb6612", "l298n"))
    """Motor driver: TB6612FNG (PWM, two direction pins and STBY per robot) or L298N (no STBY)."""


@dataclass(frozen=True)
class Sensor:
    """One Sharp GP2Y0A21YK0F: where it sits on the rim and where it looks."""

    mount_deg: float = setting(15.0, lo=-90, hi=90, unit="deg")
    """Position on the rim, degrees counter-clockwise from the nose."""
    look_deg: float = setting(15.0, lo=-90, hi=90, unit="deg")
    """Beam direction, degrees counter-clockwise from the heading (forward-looking: at most 90 either side)."""
    inset_mm: float = setting(0.0, lo=0, hi=1000, unit="mm")
    """How far the sensor face sits inside the rim; 0 = flush (touching reads 0 cm: fold-back)."""
    curve: Mapping[str, float] = setting({}, omit_empty=True)
    """This unit's own curve from `bvq calibrate`: a, b, c of V = a / (d + b) + c (d in cm, V in
    volts); none: the datasheet's typical unit. Not in the geometry hash (the LUT reads distances)."""


@dataclass(frozen=True)
class Sensors:
    """The two IR sensors and their beam model."""

    beam: str = setting("ray", choices=("ray", "cone"))
    """"ray": the Sharp's narrow beam as one ray; "cone": cone_rays rays over cone_deg, the nearest hit wins."""
    cone_deg: float = setting(30.0, lo=1, hi=120, unit="deg")
    """Width of a cone beam (the paper's "30 deg angular resolution" read as a field of view)."""
    cone_rays: int = setting(5, lo=1, hi=15)
    """Rays of a cone beam (1: the same as "ray")."""
    left: Sensor = field(default_factory=lambda: Sensor(15.0, 15.0, 0.0))
    """The left sensor (its reading slows the right wheel in the reflex)."""
    right: Sensor = field(default_factory=lambda: Sensor(-15.0, -15.0, 0.0))
    """The right sensor."""


@dataclass(frozen=True)
class Encoders:
    """Wheel encoders, counted by the board; without them the board dead-reckons from its duties."""

    kind: str = setting("quadrature", choices=("quadrature", "single", "none"))
    """"quadrature": channel A interrupts on both edges, channel B gives the direction; "single":
    one channel, the direction from the duty driven; "none": open-loop from the duties."""
    counts_per_rev: float = setting(1493.88, lo=0, hi=100_000)
    """Counts per wheel revolution as the board counts them: the Pololu 12 CPR magnetic encoder on
    the 248.98:1 gearmotor of the power model, channel A's both edges: 6 x 248.98."""


@dataclass(frozen=True)
class OdometryCal:
    """What the board's odometry takes for its wheels where they were measured (`bvq calibrate --odometry`)."""

    wheel_radius_left_mm: float = setting(0.0, lo=0, hi=500, unit="mm")
    """The left wheel's effective radius as the odometry counts it (0: drive.wheel_radius_mm)."""
    wheel_radius_right_mm: float = setting(0.0, lo=0, hi=500, unit="mm")
    """The right wheel's (0: drive.wheel_radius_mm)."""
    track_mm: float = setting(0.0, lo=0, hi=2000, unit="mm")
    """The effective distance between the wheels' contact points (0: drive.wheelbase_mm)."""


@dataclass(frozen=True)
class Bumper:
    """A bumper on bvq_hook_flags()'s bit 0, and what the odometry does while it is pressed."""

    fitted: bool = setting(False)
    """A switch (or a stall detector) wired to bit 0 of bvq_hook_flags(): the simulator presses it
    whenever the body touches something. False: the odometry never reads it."""
    odometry_share: float = setting(0.5, lo=0, hi=1)
    """While it is pressed the body is held but the wheels roll on: the odometry keeps this share
    of each step's distance (all of its turn). docs/robot.md, "A bumper for the odometry"."""

    def __bool__(self) -> bool:
        """None fitted is empty: records, hashes and written profiles leave it out, as before it existed."""
        return self != Bumper()


@dataclass(frozen=True)
class Board:
    """Which board, and its pins by role (roles left out take the board's defaults)."""

    name: str = setting(DEFAULT_BOARD)
    """A board from `bvq export --help`: arduino-mega, arduino-uno, arduino-nano, stm32f103."""
    pins: Mapping[str, int] = setting({})
    """Role -> pin: pwm_left, pwm_right, in1_left, in2_left, in1_right, in2_right, stby, enc_left_a,
    enc_left_b, enc_right_a, enc_right_b (the Blue Pill's pins are fixed)."""


@dataclass(frozen=True)
class Goal:
    """Where the board drives to, found by its own odometry."""

    x_mm: float = setting(3000.0, lo=-COORD_LIMIT_MM, hi=COORD_LIMIT_MM, unit="mm")
    """Ahead of the start pose."""
    y_mm: float = setting(0.0, lo=-COORD_LIMIT_MM, hi=COORD_LIMIT_MM, unit="mm")
    """To the left of the start pose."""
    radius_mm: float = setting(200.0, lo=10, hi=5000, unit="mm")
    """The goal zone: inside it (by its own estimate) the board stops at its closest approach to
    the goal; a robot that stops farther than this from the goal has failed."""
    stop_mm: float = setting(50.0, lo=0, hi=5000, unit="mm")
    """The board stops at once this close to the goal (by its own estimate)."""


@dataclass(frozen=True)
class RobotProfile:
    """The whole robot."""

    name: str = setting("bvq-default")
    """A name for people (it goes into reports and firmware comments)."""
    body: Body = field(default_factory=Body)
    drive: Drive = field(default_factory=Drive)
    sensors: Sensors = field(default_factory=Sensors)
    encoders: Encoders = field(default_factory=Encoders)
    board: Board = field(default_factory=Board)
    goal: Goal = field(default_factory=Goal)
    odometry: OdometryCal = field(default_factory=OdometryCal)
    bumper: Bumper = setting(None, factory=Bumper, omit_empty=True)

    # ------------------------------------------------------------ derived numbers

    @property
    def radius_m(self) -> float:
        return self.body.radius_mm / 1000.0

    @property
    def wheelbase_m(self) -> float:
        """The wheelbase in metres: the simulator's turn rate and the geometric baselines' kinematics."""
        return self.drive.wheelbase_mm / 1000.0

    @property
    def diameter_m(self) -> float:
        return 2.0 * self.radius_m

    @property
    def has_encoders(self) -> bool:
        return self.encoders.kind != "none"

    def board_options(self) -> BoardOptions:
        return BoardOptions(pins=dict(self.board.pins), encoders=self.encoders.kind, driver=self.drive.driver)

    def geometry(self) -> dict:
        """What a learned table depends on: the body, the drive's motion, the sensors and the
        encoders; not the name, the board and its pins, the driver or the goal. A table runs on
        any board (the LUT maps every ADC to the same millimetres, the duties are fractions of
        full scale); ``bvq evaluate`` with that board's profile measures its own decisions."""
        d = to_dict(self)
        d["drive"].pop("driver")
        for side in ("left", "right"):  # a unit's own curve: its LUT reads the same distances
            d["sensors"][side].pop("curve", None)
        del d["goal"], d["name"], d["board"], d["odometry"]  # the odometry's calibration: the board's belief
        d.pop("bumper", None)  # what the odometry does with a bumper: the board's belief too
        return d

    @property
    def geometry_sha(self) -> str:
        return _sha(self.geometry())

    @property
    def sha(self) -> str:
        d = to_dict(self)
        if self.odometry == OdometryCal():  # an uncalibrated profile hashes as before the table existed
            del d["odometry"]
        return _sha(d)

    def odometry_wheels(self) -> tuple[float, float, float]:
        """(left radius, right radius, track) in mm as the board's odometry takes them: the
        ``[odometry]`` calibration where it gives one, else the drive's."""
        o, d = self.odometry, self.drive
        return (o.wheel_radius_left_mm or d.wheel_radius_mm, o.wheel_radius_right_mm or d.wheel_radius_mm,
                o.track_mm or d.wheelbase_mm)


def _sha(d: dict) -> str:
    return hashlib.sha256(json.dumps(d, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _fail(key: str, msg: str) -> None:
    raise BvqError(f"{WHERE}: {key} {msg}")


def validate(p: RobotProfile) -> RobotProfile:
    """Every range, then what no robot can be: one line naming the key; returns ``p``."""
    check_ranges(p, WHERE)
    r = p.body.radius_mm
    if p.drive.wheelbase_mm > 2 * r:
        _fail("drive.wheelbase_mm", f"({p.drive.wheelbase_mm:g} mm) must fit inside the body's {2 * r:g} mm")
    for side in ("left", "right"):
        s = getattr(p.sensors, side)
        if s.inset_mm >= r:
            _fail(f"sensors.{side}.inset_mm", f"({s.inset_mm:g} mm) puts the sensor at or past the body's centre "
                                              f"(radius {r:g} mm)")
        if abs(s.look_deg - s.mount_deg) > 90:
            _fail(f"sensors.{side}.look_deg", f"({s.look_deg:g} deg) looks into the body from a sensor mounted "
                                              f"at {s.mount_deg:g} deg")
    left, right = p.sensors.left, p.sensors.right
    for what in ("mount_deg", "look_deg"):  # the reflex slows the right wheel for what the left sees
        if getattr(left, what) < getattr(right, what):
            _fail(f"sensors.left.{what}", f"({getattr(left, what):g} deg) is right of the right sensor's "
                                          f"({getattr(right, what):g} deg)")
    _check_encoders(p)
    _check_odometry(p)
    if math.hypot(p.goal.x_mm, p.goal.y_mm) <= p.goal.radius_mm:
        _fail("goal", f"({p.goal.x_mm:g}, {p.goal.y_mm:g}) mm is inside its own radius: the robot starts there")
    if p.goal.stop_mm > p.goal.radius_mm:
        _fail("goal.stop_mm", f"({p.goal.stop_mm:g} mm) must be at most goal.radius_mm ({p.goal.radius_mm:g} mm)")
    try:
        board = get_board(p.board.name)
    except BvqError as e:
        _fail("board.name", f"{p.board.name!r}: {e}")
    if not board.ticks or board.target is None:
        _fail("board.name", f"{board.name!r} is not a board a robot runs on")
    for side in ("left", "right"):
        try:
            curve.checked(f"sensors.{side}.curve", getattr(p.sensors, side).curve, board.target)
        except BvqError as e:
            raise BvqError(f"{WHERE}: {e}") from None
    if p.drive.driver == "l298n" and p.board.pins.get("stby", -1) >= 0:
        _fail("board.pins.stby", f"({p.board.pins['stby']}): an L298N has no standby input (leave stby out)")
    try:
        board.context(p.board_options())  # pins: the board names the bad one
    except BvqError as e:
        raise BvqError(f"{WHERE}: {e}") from None
    try:
        odo_params(p, board.target.pwm_max)
    except ValueError as e:
        _fail("encoders.counts_per_rev" if p.has_encoders else "drive (open-loop odometry)", f"with this drive: {e}")
    return p


def _check_encoders(p: RobotProfile) -> None:
    e = p.encoders
    if e.kind == "none":
        return
    if e.counts_per_rev <= 0:
        _fail("encoders.counts_per_rev", f"({e.counts_per_rev:g}) must be positive with {e.kind} encoders "
                                         "(kind = \"none\" for a robot without them)")
    per_tick = _counts_per_tick(p)
    if per_tick > MAX_COUNTS_PER_TICK:
        _fail("encoders.counts_per_rev", f"({e.counts_per_rev:g}) gives {per_tick:.0f} counts per 20 ms tick at full "
                                         f"speed, over the firmware's {MAX_COUNTS_PER_TICK}")


def _check_odometry(p: RobotProfile) -> None:
    """A calibrated value is the measured one, near the drive's: 0 (not calibrated) or within 20 %."""
    o, d = p.odometry, p.drive
    for key, val, nominal in (("wheel_radius_left_mm", o.wheel_radius_left_mm, d.wheel_radius_mm),
                              ("wheel_radius_right_mm", o.wheel_radius_right_mm, d.wheel_radius_mm),
                              ("track_mm", o.track_mm, d.wheelbase_mm)):
        if val and not 0.8 * nominal <= val <= 1.2 * nominal:
            _fail(f"odometry.{key}", f"({val:g} mm) is more than 20 % from the drive's {nominal:g} mm: "
                                     "recalibrate, or correct the [drive] table")


def _counts_per_tick(p: RobotProfile) -> float:
    """Encoder counts a wheel moves in one 20 ms tick at full speed."""
    rev_per_tick = p.drive.max_speed_mps * 1000 / (2 * math.pi * p.drive.wheel_radius_mm) * 0.02
    return p.encoders.counts_per_rev * rev_per_tick


def trim_params(robot: RobotProfile, pwm_max: int, decision_ticks: int) -> TrimParams | None:
    """The wheel trim's constants for a robot, or None: without encoders it cannot see its wheels."""
    if not robot.has_encoders:
        return None
    return trim.params(decision_ticks, pwm_max, _counts_per_tick(robot))


def odo_params(robot: RobotProfile, pwm_max: int) -> OdoParams:
    """The board's odometry constants for a robot (from its encoders, or from its duties)."""
    odo = _odo_params(robot, pwm_max)
    if not robot.bumper.fitted:
        return odo
    return replace(odo, held_q8=round_half_away(robot.bumper.odometry_share * HELD_ALL))


def _odo_params(robot: RobotProfile, pwm_max: int) -> OdoParams:
    """The constants from the wheels alone."""
    d, e, g = robot.drive, robot.encoders, robot.goal
    left, right, track = robot.odometry_wheels()
    if robot.has_encoders:
        odo = encoder_params(left, e.counts_per_rev, track, d.max_speed_mps, g.stop_mm, g.radius_mm, right)
        if e.kind != "single":
            return odo
        if pwm_max > wheel_dir.PWM_MAX:
            raise BvqError(f"single-channel encoders need a PWM of at most {wheel_dir.PWM_MAX}, not {pwm_max}")
        return replace(odo, wheel_k=wheel_dir.lag_k(d.motor_tau_s))
    return open_loop_params(pwm_max, track, d.max_speed_mps, g.stop_mm, g.radius_mm,
                            left / d.wheel_radius_mm, right / d.wheel_radius_mm)
