"""The stage context: what every strategy may read to build itself, and the robot's kind."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeGuard

import numpy as np

from hwpg_cli.language.parser import ScriptState
from hwpg_cli.parameters import WalkParameters
from hwpg_cli.steps.footsteps import Pose2D

if TYPE_CHECKING:
    from hwpg_cli.robot.multibody import MultibodyRobot
    from hwpg_cli.robot.point_mass import PointMassRobot

    Robot = MultibodyRobot | PointMassRobot


def is_multibody(robot: Robot) -> TypeGuard[MultibodyRobot]:
    """Whether ``robot`` has a multibody model (posture, multibody ZMP), or is a point mass."""
    return bool(robot.multibody)


@dataclass(frozen=True, eq=False)
class StageContext:
    """What strategies may read to build themselves.

    Attributes:
        state: the parsed script.
        params: the core parameters.
        robot: a MultibodyRobot or a PointMassRobot (:func:`is_multibody` tells which).
        left0, right0: initial sole poses.
        half_spacing: half the distance between the initial feet [m].
        com0: initial CoM [m]; com_reference: CoM of the reference pose [m].
        zmp_origin: where the ZMP chain starts (robot file ``zmp_start``).
    """

    state: ScriptState
    params: WalkParameters
    robot: Robot
    left0: Pose2D
    right0: Pose2D
    half_spacing: float
    com0: np.ndarray
    com_reference: np.ndarray
    zmp_origin: Pose2D
