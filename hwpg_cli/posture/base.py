"""The posture-realization family: CoM and feet → whole-body configurations."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from hwpg_cli.core.registry import NamedRegistry, Strategy
from hwpg_cli.feet.base import FeetTrajectories


@dataclass(frozen=True, eq=False)
class Posture:
    """Whole-body configurations of a motion.

    Attributes:
        q: (rows, nq) configurations in pinocchio order (free flyer first).
        leg_reach: (rows, 2) hip–ankle distance over the leg length, left and right.
    """

    q: np.ndarray
    leg_reach: np.ndarray


class PostureRealizer(Strategy, Protocol):
    """Realizes a CoM and feet motion as whole-body configurations (multibody robots)."""

    def realize(self, com: np.ndarray, com_yaw: np.ndarray, feet: FeetTrajectories, time: np.ndarray) -> Posture:
        """Configurations that put the feet on ``feet`` for the CoM ``com`` (rows, 3) and yaw (rows,)."""
        ...


#: strategy name → class; strategies add themselves when their module is imported
POSTURE_REALIZERS: NamedRegistry[PostureRealizer] = NamedRegistry("posture realizer")
register_posture_realizer = POSTURE_REALIZERS.register
