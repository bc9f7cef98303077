"""Footstep data: relative steps as the script says them, absolute footsteps as planned."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hwpg_cli.language.tokens import Location

LEFT, RIGHT = 1, -1


def side_name(side: int) -> str:
    return "left" if side == LEFT else "right"


@dataclass(frozen=True)
class Pose2D:
    """A planar pose on the ground: position [m] and yaw [rad]."""

    x: float
    y: float
    yaw: float

    def compose(self, dx: float, dy: float, dyaw: float) -> Pose2D:
        """jrl-walkgen's step chaining: the offset is expressed in the frame of the *new* pose.

        Args:
            dx, dy: offset [m]; dyaw: yaw change [rad].
        """
        yaw = self.yaw + dyaw
        c, s = math.cos(yaw), math.sin(yaw)
        return Pose2D(self.x + c * dx - s * dy, self.y + s * dx + c * dy, yaw)


@dataclass(frozen=True)
class RelativeStep:
    """One step as the script gives it (``:stepseq`` triplet, ``:arc`` chord, …).

    Attributes:
        x, y: offset from the previous support [m], in the new support's frame.
        yaw: yaw change [deg].
        tss: single-support time of this step's swing [s] (walk mode 5), or None for the default.
        tds: double-support time before it [s] (walk mode 5), or None.
        loc: where the script wrote it; y_loc: where it wrote its y, if apart.
    """

    x: float
    y: float
    yaw: float
    loc: Location
    tss: float | None = None
    tds: float | None = None
    y_loc: Location | None = None

    @property
    def where_y(self) -> Location:
        return self.y_loc or self.loc


@dataclass(frozen=True)
class Footstep:
    """One swing of the plan: foot ``side`` travels from ``start`` to ``target``.

    Attributes:
        index: swing number, from 0.
        side: the swinging foot (+1 left, −1 right).
        start, target: sole poses before and after the swing (world).
        support: pose of the supporting foot during the swing (world).
        zmp_support: the ZMP chain point while it supports (world) [m].
        zmp_target: the ZMP chain point of the landing foot [m].
        tss: single-support time of the swing [s]; tds: double support before it [s].
        loc: the script location of the step.
    """

    index: int
    side: int
    start: Pose2D
    target: Pose2D
    support: Pose2D
    zmp_support: Pose2D
    zmp_target: Pose2D
    tss: float
    tds: float
    loc: Location


@dataclass(frozen=True)
class StepOverDesign:
    """What the step-over planner decided for the later stages.

    Attributes:
        lead, trail: indices of the leading and the trailing swing over the obstacle.
        foot_pitch: pitch of the leading and the trailing foot over it [rad].
    """

    lead: int
    trail: int
    foot_pitch: tuple[float, float]


@dataclass(frozen=True)
class StepPlan:
    """The whole walk in absolute terms.

    Attributes:
        left0, right0: initial sole poses.
        zmp_start: where the ZMP reference starts (the world origin, as jrl-walkgen's chain).
        first_support: the foot that supports first (+1 left, −1 right).
        steps: the swings in order.
        com_height: a CoM height chosen by the planner [m] (None: the script's).
        step_over: the step-over planner's design (None for other planners).
        extra: planner datasets for the trajectory file only, dataset path → (array, units, frame).
    """

    left0: Pose2D
    right0: Pose2D
    zmp_start: Pose2D
    first_support: int
    steps: tuple[Footstep, ...]
    com_height: float | None = None
    step_over: StepOverDesign | None = None
    extra: dict = field(default_factory=dict)

    def initial(self, side: int) -> Pose2D:
        return self.left0 if side == LEFT else self.right0
