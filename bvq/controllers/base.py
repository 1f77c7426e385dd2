"""The one interface every controller implements, so experiments treat them all alike."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the world is passed in, never imported at run time: no cycle with bvq.sim
    from bvq.sim.world import Sensing, World


class Controller(ABC):
    """Maps what the robot senses to wheel PWM fractions, once per 50 Hz tick.

    ``knows`` states honestly what information the controller uses beyond the two IR sensors
    and the goal bearing (a global map, obstacle velocities, ...): the report prints it.
    """

    name: str = "controller"
    knows: str = "two IR ranges + goal bearing"

    def reset(self, world: World) -> None:
        """Called after ``world.reset``; planners read the map here."""

    @abstractmethod
    def act(self, world: World, sensing: Sensing) -> tuple[float, float]:
        """Left and right wheel PWM fractions in [-1, 1] for the next tick."""

    @abstractmethod
    def memory_bytes(self) -> int:
        """Bytes of state and tables the controller needs on a robot (its footprint)."""
