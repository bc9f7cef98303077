"""The foot-trajectory family: one Protocol, a result type and a registry."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from hwpg_cli.core.registry import NamedRegistry, Strategy
from hwpg_cli.robot.robot_file import SoleSpec
from hwpg_cli.steps.footsteps import StepPlan
from hwpg_cli.steps.timeline import Timeline


@dataclass(frozen=True, eq=False)
class FootTrajectory:
    """One sole frame over the timeline.

    Attributes:
        position: (N, 3) sole frame origin [m], world.
        yaw: (N,) [rad]; pitch: (N,) [rad] (rotation about the sole's y axis, after the yaw).
        contact: (N,) True while the foot supports.
        extra: strategy-specific per-sample data (e.g. a toe angle).
    """

    position: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    contact: np.ndarray
    extra: dict = field(default_factory=dict)

    def rotation(self) -> np.ndarray:
        """(N, 3, 3) orientation R_z(yaw)·R_y(pitch)."""
        return rot_z_y(self.yaw, self.pitch)

    def quaternion(self) -> np.ndarray:
        """(N, 4) orientation as x, y, z, w."""
        hy, hp = self.yaw / 2, self.pitch / 2
        cy, sy, cp, sp = np.cos(hy), np.sin(hy), np.cos(hp), np.sin(hp)
        # q = q_z(yaw) ⊗ q_y(pitch)
        return np.column_stack((-sy * sp, cy * sp, sy * cp, cy * cp))


def rot_z_y(yaw: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    R = np.empty(yaw.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 0, 2] = cy * cp, -sy, cy * sp
    R[..., 1, 0], R[..., 1, 1], R[..., 1, 2] = sy * cp, cy, sy * sp
    R[..., 2, 0], R[..., 2, 1], R[..., 2, 2] = -sp, 0.0, cp
    return R


@dataclass(frozen=True, eq=False)
class FeetTrajectories:
    left: FootTrajectory
    right: FootTrajectory

    def side(self, side: str) -> FootTrajectory:
        return self.left if side == "left" else self.right


class FootTrajectoryGenerator(Strategy, Protocol):
    """Builds the sole trajectories.

    A generator whose feet depend on the CoM (a passive toe joint turns with the
    CoM's acceleration) also defines ``with_com(feet, com, timeline) ->
    FeetTrajectories``: the pipeline calls it after stage 1 and realizes the
    posture on its result.
    """

    def generate(self, plan: StepPlan, timeline: Timeline, sole: SoleSpec) -> FeetTrajectories: ...


#: strategy name → class; strategies add themselves when their module is imported
FOOT_TRAJECTORIES: NamedRegistry[FootTrajectoryGenerator] = NamedRegistry("foot-trajectory strategy")
register_foot_trajectory = FOOT_TRAJECTORIES.register
