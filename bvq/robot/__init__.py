"""The robot profile (``robot.toml``): one description of the robot everything else reads.

:func:`load` reads a file (or gives the shipped default), :func:`from_dict` a policy file's
record of one, :func:`toml_text` writes the commented file ``bvq robot init`` makes.
"""

from bvq.robot.io import DEFAULT, from_dict, load, toml_text
from bvq.robot.match import on_board, robot_for, trained_for
from bvq.robot.profile import RobotProfile, validate

__all__ = ["DEFAULT", "RobotProfile", "from_dict", "load", "on_board", "robot_for", "toml_text", "trained_for", "validate"]
