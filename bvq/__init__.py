"""bvq: Q-learning Braitenberg vehicles, from pymunk simulation to verified int8 firmware."""

__version__ = "0.1.0"
