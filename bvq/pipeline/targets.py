"""Microcontroller targets: the numbers of a board that the decision pipeline depends on."""

from __future__ import annotations

from dataclasses import dataclass

from bvq.errors import BvqError


@dataclass(frozen=True)
class Target:
    """ADC and PWM resolution of a board, and its clock (for cycles -> microseconds)."""

    name: str
    adc_bits: int
    vref_mv: int
    pwm_max: int
    f_cpu_hz: int

    @property
    def adc_max(self) -> int:
        return (1 << self.adc_bits) - 1

    def adc_code(self, volts: float) -> int:
        """ADC counts for an input voltage, as the successive-approximation ADC truncates."""
        code = int(volts * 1000.0 * (1 << self.adc_bits) / self.vref_mv)
        return min(max(code, 0), self.adc_max)


TARGETS: dict[str, Target] = {
    # ATmega2560: 10-bit ADC on AVCC = 5 V; analogWrite 0..255; 16 MHz.
    "arduino-mega": Target("arduino-mega", adc_bits=10, vref_mv=5000, pwm_max=255, f_cpu_hz=16_000_000),
    # STM32F103 Blue Pill: 12-bit ADC on 3.3 V; TIM PWM with 1000 steps; 72 MHz.
    "stm32f103": Target("stm32f103", adc_bits=12, vref_mv=3300, pwm_max=1000, f_cpu_hz=72_000_000),
}

#: The simulator trains on the Mega's quantization unless told otherwise ("train what you flash").
DEFAULT_TARGET = "arduino-mega"

#: The control tick of every generated firmware (50 Hz, the paper's rate) and the simulator's
#: default: a Q-table is a controller for the tick it was trained at.
TICK_US = 20_000
TICK_HZ = 1_000_000 // TICK_US


def get_target(name: str) -> Target:
    try:
        return TARGETS[name]
    except KeyError:
        raise BvqError(f"unknown target {name!r} (choose from {', '.join(TARGETS)})") from None
