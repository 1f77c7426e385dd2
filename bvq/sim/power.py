"""Electrical power of the robot: two DC gearmotors on an H-bridge, constant electronics, a battery.

Pure arithmetic (no pymunk, no world): the energy meter in :mod:`bvq.sim.energy`
feeds it, per 50 Hz tick, each wheel's applied PWM fraction and actual angular speed.
Every number below names its source; ``docs/energy.md`` explains the choices.

Averaged-PWM model of one wheel (the H-bridge alternates drive and short brake, so the
armature sees on average ``duty * V`` through the same two MOSFETs in either phase)::

    u = f * v_full                      average terminal voltage at PWM fraction f in [-1, 1]
    i = (u - k_w * omega) / (R_a + R_on)  armature current, signed (A)
    P_batt = max(0, u * i)              drawn from the pack; regeneration is not credited

``k_w`` is the back-EMF constant seen at the wheel (motor Ke times gear ratio, V*s/rad),
``omega`` the wheel's angular speed (rad/s). A wheel held still while driven (pushing a
wall) has ``omega = 0`` and draws ``f * v_full / (R_a + R_on)``: the stall current at that duty.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

G = 9.81  #: m/s^2
RPM = 2.0 * math.pi / 60.0  #: rad/s per rpm
KG_MM = G / 1000.0  #: N*m per kg*mm (datasheet torque unit)


@dataclass(frozen=True)
class MotorSpec:
    """A brushed DC gearmotor as its datasheet gives it, at the rated voltage."""

    name: str
    v_rated: float  #: V
    no_load_rpm: float  #: output shaft
    no_load_current_a: float
    stall_current_a: float
    stall_torque_nm: float  #: output shaft (datasheet extrapolation)
    gear_ratio: float
    source: str

    @property
    def r_armature(self) -> float:
        """Winding plus brush resistance, from stall: R = V / I_stall (ohm)."""
        return self.v_rated / self.stall_current_a

    @property
    def k_wheel(self) -> float:
        """Back-EMF constant at the output shaft, V*s/rad: (V - I0*R) / omega_no_load."""
        return (self.v_rated - self.no_load_current_a * self.r_armature) / (self.no_load_rpm * RPM)

    @property
    def ke_motor(self) -> float:
        """Back-EMF (= ideal torque) constant of the bare motor, V*s/rad = N*m/A."""
        return self.k_wheel / self.gear_ratio

    @property
    def gearbox_efficiency(self) -> float:
        """Output stall torque over the ideal torque k_w*(I_stall - I0): what the gears keep."""
        return self.stall_torque_nm / (self.k_wheel * (self.stall_current_a - self.no_load_current_a))


#: Pololu #1095, 250:1 Micro Metal Gearmotor LP 6V. Datasheet "Micro Metal Gearmotors",
#: rev 4.1 (June 2019), performance summary, LP 6V, 248.98:1 row: no load 54 rpm at 0.02 A;
#: stall extrapolation 17 kg*mm at 0.36 A (at 6 V). Its 54 rpm at 6 V is 0.34 m/s on a 6 cm
#: wheel: the firmware's full scale caps it at the paper's 0.3 m/s (see ``calibrated``).
POLOLU_LP_6V_250 = MotorSpec(
    name="Pololu 250:1 Micro Metal Gearmotor LP 6V (#1095)",
    v_rated=6.0,
    no_load_rpm=54.0,
    no_load_current_a=0.02,
    stall_current_a=0.36,
    stall_torque_nm=17.0 * KG_MM,
    gear_ratio=248.98,
    source="Pololu Micro Metal Gearmotors datasheet rev 4.1 (2019-06), LP 6V, 248.98:1 row",
)


@dataclass(frozen=True)
class DriverSpec:
    """The H-bridge: series resistance of the conducting switches and its own supply current."""

    name: str
    r_on_ohm: float  #: upper + lower MOSFET of one channel
    quiescent_a: float  #: logic supply current while enabled
    source: str


#: Toshiba TB6612FNG datasheet: output saturation voltage Vsat(U+L) 0.5 V typ at Io = 1 A
#: (i.e. 0.5 ohm upper + lower); ICC 1.5 mA typ at VCC = 5.5 V. Driven in CW/CCW + PWM
#: mode the off-phase is a short brake through both low-side switches, so the same ~0.5 ohm
#: is in series in either phase and the current may reverse (regeneration into VM).
TB6612FNG = DriverSpec(
    name="Toshiba TB6612FNG",
    r_on_ohm=0.5,
    quiescent_a=0.0015,
    source="TB6612FNG datasheet: Vsat(U+L) 0.5 V typ at 1 A; ICC(5.5 V) 1.5 mA typ",
)


@dataclass(frozen=True)
class ElectronicsSpec:
    """Everything that draws current whatever the wheels do, fed from the pack through a
    linear regulator (so the pack supplies the same current at its own voltage)."""

    name: str
    board_a: float
    sensor_a: float  #: per sensor
    n_sensors: int
    source: str

    @property
    def current_a(self) -> float:
        return self.board_a + self.n_sensors * self.sensor_a


#: Arduino Mega 2560 R3 on VIN through its NCP1117 5 V regulator: ~70 mA for the bare board
#: (ATmega2560 at 16 MHz ~20 mA per its datasheet, plus the ATmega16U2 USB bridge, power LED
#: and regulator; measured bare Mega boards draw 50-90 mA). Sharp GP2Y0A21YK0F: average
#: supply current 30 mA typ (datasheet, 40 mA max), two of them.
MEGA_2560_TWO_SHARP = ElectronicsSpec(
    name="Arduino Mega 2560 R3 + 2x Sharp GP2Y0A21YK0F",
    board_a=0.070,
    sensor_a=0.030,
    n_sensors=2,
    source="Mega 2560 bare-board estimate 70 mA (50-90 mA measured range); GP2Y0A21YK0F datasheet 30 mA typ",
)


@dataclass(frozen=True)
class BatterySpec:
    name: str
    v_nominal: float
    capacity_ah: float
    usable_fraction: float  #: share of the rated capacity a run may use
    source: str

    @property
    def usable_wh(self) -> float:
        return self.capacity_ah * self.v_nominal * self.usable_fraction


#: The paper's "2000 mAh lithium battery", as a 2S Li-ion pack: 7.4 V nominal (6.0-8.4 V) is
#: above the Mega's VIN minimum with the 1117 regulator's ~1.1 V dropout, and the 6 V motors
#: get a capped duty. 80 % usable: stop at ~3.3 V/cell under load and allow for capacity loss
#: at the ~0.1 C rate and ageing.
LIION_2S_2000 = BatterySpec(
    name="2S Li-ion 7.4 V 2000 mAh",
    v_nominal=7.4,
    capacity_ah=2.0,
    usable_fraction=0.8,
    source="paper (2000 mAh lithium); 2S and 80 % usable are our choices (docs/energy.md)",
)

#: The paper's ~6 h claim, for side-by-side printing.
PAPER_BATTERY_LIFE_H = 6.0


def battery_life_h(battery: BatterySpec, mean_power_w: float) -> float:
    """Hours of continuous running: usable energy / mean electrical power."""
    if mean_power_w <= 0.0:
        return math.inf
    return battery.usable_wh / mean_power_w


@dataclass(frozen=True)
class PowerModel:
    """Both wheels, the driver, the electronics and the pack.

    ``v_full`` is the average motor voltage at PWM fraction 1.0: the firmware scales duty by
    ``v_full / V_battery`` (battery-compensated), so the model does not depend on the state of
    charge. Use :meth:`calibrated` to choose it from the robot's top speed.
    """

    motor: MotorSpec = POLOLU_LP_6V_250
    driver: DriverSpec = TB6612FNG
    electronics: ElectronicsSpec = MEGA_2560_TWO_SHARP
    battery: BatterySpec = LIION_2S_2000
    v_full: float = 6.0
    #: cached per-instance constants (derived in __post_init__)
    k_w: float = field(init=False, repr=False)
    r_total: float = field(init=False, repr=False)
    p_const_w: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "k_w", self.motor.k_wheel)
        object.__setattr__(self, "r_total", self.motor.r_armature + self.driver.r_on_ohm)
        i_const = self.electronics.current_a + self.driver.quiescent_a
        object.__setattr__(self, "p_const_w", i_const * self.battery.v_nominal)

    @classmethod
    def calibrated(
        cls,
        max_speed_mps: float = 0.3,
        wheel_radius_m: float = 0.06,
        mass_kg: float = 0.5,
        rolling_coeff: float = 0.02,
        **specs,
    ) -> "PowerModel":
        """The model whose wheels run at ``max_speed_mps`` at full PWM on flat floor.

        Cruising load per wheel: rolling resistance ``rolling_coeff * m * g / 2`` at the rim
        (0.02: rubber tyre on a hard floor), turned into armature current through the
        datasheet torque constant including the gearbox loss, on top of the no-load current.
        ``v_full`` is then back-EMF at top speed plus the resistive drop at that current.
        """
        m = cls(**specs)
        omega_max = max_speed_mps / wheel_radius_m
        rolling_nm = rolling_coeff * mass_kg * G / 2.0 * wheel_radius_m
        i_cruise = m.motor.no_load_current_a + rolling_nm / (m.k_w * m.motor.gearbox_efficiency)
        return replace(m, v_full=m.k_w * omega_max + i_cruise * m.r_total)

    # ---- per wheel -------------------------------------------------------------------

    def motor_current(self, duty: float, omega: float) -> float:
        """Armature current (A, signed) at PWM fraction ``duty`` and wheel speed ``omega`` rad/s."""
        return (duty * self.v_full - self.k_w * omega) / self.r_total

    def motor_power(self, duty: float, omega: float) -> tuple[float, float]:
        """(battery power W >= 0, armature current A) of one wheel."""
        u = duty * self.v_full
        i = (u - self.k_w * omega) / self.r_total
        p = u * i
        return (p if p > 0.0 else 0.0), i

    def stall_current(self, duty: float = 1.0) -> float:
        return abs(duty) * self.v_full / self.r_total

    # ---- whole robot -----------------------------------------------------------------

    def power(self, duty_l: float, duty_r: float, omega_l: float, omega_r: float) -> tuple[float, float]:
        """(total battery power W, larger |armature current| A) for one instant."""
        v, k, r = self.v_full, self.k_w, self.r_total
        ul, ur = duty_l * v, duty_r * v
        il, ir = (ul - k * omega_l) / r, (ur - k * omega_r) / r
        pl, pr = ul * il, ur * ir
        p = self.p_const_w + (pl if pl > 0.0 else 0.0) + (pr if pr > 0.0 else 0.0)
        return p, max(abs(il), abs(ir))

    def battery_life_h(self, mean_power_w: float) -> float:
        return battery_life_h(self.battery, mean_power_w)

    def describe(self) -> dict[str, float | str]:
        """The derived numbers docs/energy.md quotes (and ``bvq energy --params`` prints)."""
        mo = self.motor
        return {
            "motor": mo.name,
            "R_a_ohm": mo.r_armature,
            "R_total_ohm": self.r_total,
            "k_wheel_V_s_per_rad": self.k_w,
            "Ke_motor_V_s_per_rad": mo.ke_motor,
            "gearbox_efficiency": mo.gearbox_efficiency,
            "v_full_V": self.v_full,
            "duty_cap_at_nominal": self.v_full / self.battery.v_nominal,
            "stall_current_full_A": self.stall_current(1.0),
            "electronics_W": self.p_const_w,
            "battery": self.battery.name,
            "usable_Wh": self.battery.usable_wh,
        }


DEFAULT_MODEL = PowerModel.calibrated()
