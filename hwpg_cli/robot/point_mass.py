"""A point-mass (cart-table) robot: a CoM and two feet, no multibody model."""

from __future__ import annotations

import numpy as np

from hwpg_cli.robot.robot_file import RobotSpec


class PointMassRobot:
    """The robot of a ``kind = "point-mass"`` robot file.

    Attributes:
        com0: initial CoM at rest [m].
        sole0: initial sole positions ``{"left": (3,), "right": (3,)}`` [m].
        mass: [kg].
    """

    multibody = False

    def __init__(self, spec: RobotSpec):
        self.spec = spec
        self.com0 = np.array(spec.com)
        self.sole0 = {side: np.array(spec.legs[side].sole_position) for side in ("left", "right")}
        self.mass = spec.mass
        self.model_label = "point mass"
