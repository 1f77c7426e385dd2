"""The numbers of a board that the decision pipeline depends on (the boards are in :mod:`bvq.boards`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Target:
    """ADC and PWM resolution of a board, and its clock (for cycles -> microseconds)."""

    name: str
    adc_bits: int
    vref_mv: int
    pwm_max: int
    f_cpu_hz: int
    #: the motors run forward only (no direction pins: the ATtiny85): the tick drives a negative
    #: duty as 0, and the open-loop odometry integrates what it drove (:func:`bvq.pipeline.tick.settle`)
    forward_only: bool = False
    #: the widest product one multiply instruction gives (8 x 8 on an AVR, 32 x 32 on a
    #: Cortex-M3): which exact reflex product is cheapest (:func:`bvq.codegen.core.reflex_mul`)
    mul_bits: int = 8

    @property
    def adc_max(self) -> int:
        return (1 << self.adc_bits) - 1

    def adc_code(self, volts: float) -> int:
        """ADC counts for an input voltage, as the successive-approximation ADC truncates."""
        code = int(volts * 1000.0 * (1 << self.adc_bits) / self.vref_mv)
        return min(max(code, 0), self.adc_max)


#: The control tick of every generated firmware (50 Hz, the paper's rate) and the simulator's
#: default: a Q-table is a controller for the tick it was trained at.
TICK_US = 20_000
TICK_HZ = 1_000_000 // TICK_US

