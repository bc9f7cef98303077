"""The posture-realization family: CoM and feet → whole-body configurations."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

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


class PostureRealizer(Protocol):
    name: str

    def realize(self, com: np.ndarray, com_yaw: np.ndarray, feet: FeetTrajectories, time: np.ndarray) -> Posture:
        """Configurations that put the feet on ``feet`` for the CoM ``com`` (rows, 3) and yaw (rows,)."""
        ...


POSTURE_REALIZERS: dict[str, type] = {}


def register_posture_realizer(cls: type) -> type:
    POSTURE_REALIZERS[cls.name] = cls
    return cls
