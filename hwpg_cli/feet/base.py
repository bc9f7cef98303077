"""The foot-trajectory family: one Protocol, a result type and a registry."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from hwpg_cli.core.registry import NamedRegistry, Strategy
from hwpg_cli.geometry.rotations import yaw_pitch_to_matrix, yaw_pitch_to_quat
from hwpg_cli.robot.robot_file import SoleSpec
from hwpg_cli.steps.footsteps import StepPlan
from hwpg_cli.steps.timeline import Timeline

if TYPE_CHECKING:
    from hwpg_cli.com.base import ComTrajectory


@dataclass(frozen=True)
class ToeJoint:
    """A passive toe joint of the sole (the toe gait's).

    Attributes:
        position: toe joint x in the sole frame [m]; length: toe joint → toe tip [m].
        kp: spring constant [N·m/rad]; kd: damper constant [N·m·s/rad].
    """

    position: float
    length: float
    kp: float
    kd: float


@dataclass(frozen=True, eq=False)
class FootTrajectory:
    """One sole frame over the timeline.

    Attributes:
        position: (N, 3) sole frame origin [m], world.
        yaw: (N,) [rad]; pitch: (N,) [rad] (rotation about the sole's y axis, after the yaw).
        contact: (N,) True while the foot supports.
        extra: strategy-specific datasets for the trajectory file only (name → (array, units, frame)).
        toe: the foot's passive toe joint (None: a rigid sole); toe_angle: (N,) the toe segment's
            angle θ relative to the sole [rad] (0: in line with it).
    """

    position: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    contact: np.ndarray
    extra: dict = field(default_factory=dict)
    toe: ToeJoint | None = None
    toe_angle: np.ndarray | None = None

    def rows(self, rows: int) -> FootTrajectory:
        """The first ``rows`` samples (per-sample extras cut too; the others kept whole)."""
        n = self.contact.shape[0]
        extra = {k: ((v[0][:rows] if np.ndim(v[0]) >= 1 and np.shape(v[0])[0] == n else v[0]),) + tuple(v[1:])
                 for k, v in self.extra.items()}
        toe_angle = self.toe_angle[:rows] if self.toe_angle is not None else None
        return FootTrajectory(self.position[:rows], self.yaw[:rows], self.pitch[:rows], self.contact[:rows], extra,
                              self.toe, toe_angle)

    def rotation(self) -> np.ndarray:
        """(N, 3, 3) orientation R_z(yaw)·R_y(pitch)."""
        return yaw_pitch_to_matrix(self.yaw, self.pitch)

    def quaternion(self) -> np.ndarray:
        """(N, 4) orientation as x, y, z, w."""
        return yaw_pitch_to_quat(self.yaw, self.pitch)


def landed_until(plan: StepPlan, timeline: Timeline) -> list[int]:
    """Per step, the sample where its foot next lifts off (the end of the plan if it never does):
    a landed foot is written on its target up to there, not to the end (linear in the walk's length)."""
    out = [timeline.total] * len(plan.steps)
    lift: dict[int, int] = {}  # side → the sample its foot next lifts off
    for i in reversed(range(len(plan.steps))):
        side = plan.steps[i].side
        out[i] = lift.get(side, timeline.total)
        lift[side] = timeline.swings[i].ss
    return out


@dataclass(frozen=True, eq=False)
class FeetTrajectories:
    left: FootTrajectory
    right: FootTrajectory

    def side(self, side: str) -> FootTrajectory:
        return self.left if side == "left" else self.right

    def rows(self, rows: int) -> FeetTrajectories:
        """Both feet cut to their first ``rows`` samples (:meth:`FootTrajectory.rows`)."""
        return FeetTrajectories(self.left.rows(rows), self.right.rows(rows))


class FootTrajectoryGenerator(Strategy, Protocol):
    """Builds the sole trajectories.

    A generator whose feet depend on the CoM (a passive toe joint turns with the
    CoM's acceleration) is also a :class:`ComDependentFeet`: stage 1 calls its
    ``with_com`` after the CoM, and the posture is realized on its result.
    """

    def generate(self, plan: StepPlan, timeline: Timeline, sole: SoleSpec) -> FeetTrajectories: ...


@runtime_checkable
class ComDependentFeet(Protocol):
    """Feet that are finished once the stage-1 CoM is known."""

    def with_com(self, feet: FeetTrajectories, com: ComTrajectory, plan: StepPlan,
                 timeline: Timeline) -> FeetTrajectories:
        """The final feet (rows) from the CoM-independent ones ``feet`` and the stage-1 CoM."""
        ...


#: strategy name → class; strategies add themselves when their module is imported
FOOT_TRAJECTORIES: NamedRegistry[FootTrajectoryGenerator] = NamedRegistry("foot-trajectory strategy")
register_foot_trajectory = FOOT_TRAJECTORIES.register
