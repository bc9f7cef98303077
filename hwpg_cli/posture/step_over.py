"""Upper-body motion while stepping over an obstacle (paper section 6.2.3, jrl-walkgen's UpperBodyMotion).

The waist yaws to clear room between the legs: while the leading foot swings
over the obstacle the waist turns by ``:stepoverwaistyaw`` (quintic, zero
velocity and acceleration at both ends) so that the leading hip advances, holds
that yaw through the double support over the obstacle, and turns back while
the trailing foot swings over. The torso yaw joint (the first yaw joint above
the free flyer that is not a leg joint: Talos's ``torso_1_joint``) turns the
other way by the same angle, so the chest, the arms and the head keep facing
the walking direction; the torso pitch joint keeps its reference angle. The
``:armparameters`` arm swing is computed in the walking frame and scaled down
(one constant per arm, not a clip) where the long steps would swing an arm
past its joint limits. The rest is the waist-bound realization
(:mod:`hwpg_cli.posture.waist_bound`): the waist bound to the CoM, the leg IK,
the joint limits checked (the torso yaw and arm joints among them).

The swings over the obstacle are found in the feet: a run of samples off the
ground that starts before the obstacle's front face and ends past its back face.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from hwpg_cli.core.context import StageContext
from hwpg_cli.errors import JointLimitExceeded
from hwpg_cli.feet.base import FeetTrajectories
from hwpg_cli.feet.polynomial import quintic_blend
from hwpg_cli.geometry.rotations import yaw_to_matrix
from hwpg_cli.language.registry import Arg, parameter
from hwpg_cli.planners.obstacle import Obstacle, obstacle_from_state
from hwpg_cli.posture.arm_swing import arm_swing_angles
from hwpg_cli.posture.base import Posture, register_posture_realizer
from hwpg_cli.posture.waist_bound import WaistBoundRealization
from hwpg_cli.robot.robot_file import SIDES

NAME = "step-over upper body"
WAIST_YAW_DEFAULT = 15.0  # [deg]; Talos's rear hip-yaw limit (20°) caps it, HRP-2 used 25°
ARM_ROOM = 0.01  # [rad] the arm swing stops this short of the joint limits

parameter("stepoverwaistyaw", Arg("angle", float, "deg", minimum=0.0, maximum=45.0), default=(WAIST_YAW_DEFAULT,),
          handler=NAME, help="waist yaw during the double support over the obstacle (the leading hip forward); "
                             "the torso turns back by as much")


def torso_yaw_joint(robot) -> int | None:
    """Configuration index of the torso yaw joint (a z joint right above the free flyer, not a leg's), or None."""
    model = robot.model
    legs = {j for s in SIDES for j in robot.legs[s].joint_ids}
    for j in range(2, model.njoints):
        if model.parents[j] != 1 or j in legs or model.joints[j].nq != 1:
            continue
        kind = model.joints[j].shortname().removeprefix("JointModel")
        if kind == "RZ" and np.allclose(model.jointPlacements[j].rotation[:, 2], [0.0, 0.0, 1.0], atol=1e-6):
            return int(model.joints[j].idx_q)
    return None


def swings_over(feet: FeetTrajectories, obstacle: Obstacle, rows: int) -> list[tuple[int, int, int]]:
    """(first sample off the ground, first sample back on it, side) of each swing across the obstacle, in time order."""
    out = []
    for side, s in (("left", 1), ("right", -1)):
        f = feet.side(side)
        c = np.concatenate(([True], f.contact[:rows], [True]))
        starts = np.flatnonzero(c[:-1] & ~c[1:])
        ends = np.flatnonzero(~c[:-1] & c[1:])
        for a, b in zip(starts, ends):
            before = obstacle.to_local(f.position[max(int(a) - 1, 0)])[0]
            after = obstacle.to_local(f.position[min(int(b), rows - 1)])[0]
            if before < 0.0 and after > obstacle.d:
                out.append((int(a), int(b), s))
    return sorted(out)


def waist_yaw_profile(feet: FeetTrajectories, obstacle: Obstacle, rows: int, yaw: float) -> np.ndarray:
    """(rows,) waist yaw added to the CoM yaw [rad]: up over the leading swing, held, back over the trailing one."""
    psi = np.zeros(rows)
    sw = swings_over(feet, obstacle, rows)
    if len(sw) < 2 or yaw == 0.0:
        return psi
    (a0, a1, lead), (b0, b1, _) = sw[0], sw[1]
    top = -lead * yaw  # the leading hip forward: a left lead turns the waist clockwise
    k = np.arange(rows)
    up = quintic_blend((k - a0) / max(a1 - a0, 1))
    down = quintic_blend((k - b0) / max(b1 - b0, 1))
    psi[:] = top * np.where(k < b0, up, 1.0 - down)
    return psi


@register_posture_realizer
class StepOverUpperBody(WaistBoundRealization):
    """The waist-bound realization with the waist yaw and torso counter-yaw of the step over."""

    name = NAME

    def __init__(self, robot, arm_gain: float, com_reference: np.ndarray, obstacle: Obstacle, waist_yaw: float):
        """
        Args:
            robot, arm_gain, com_reference: as :class:`WaistBoundRealization`.
            obstacle: the box.
            waist_yaw: ``:stepoverwaistyaw`` [rad].
        """
        super().__init__(robot, 0.0, com_reference)  # the arm swing is done here, within the joint limits
        self.swing_gain = arm_gain
        self.obstacle = obstacle
        self.waist_yaw = waist_yaw
        self.torso_yaw = torso_yaw_joint(robot)

    @classmethod
    def from_context(cls, ctx: StageContext) -> StepOverUpperBody:
        state = ctx.state
        return cls(ctx.robot, ctx.params.arm_gain, ctx.com_reference, obstacle_from_state(state),
                   math.radians(float(state.values.get("stepoverwaistyaw", WAIST_YAW_DEFAULT))))

    def moving_joints(self) -> list[int]:
        idx = super().moving_joints()
        if self.swing_gain and self.robot.arm_swing is not None:
            idx += list(self.robot.arm_swing.q_idx.values())
        return idx + ([self.torso_yaw] if self.torso_yaw is not None else [])

    def arm_swing(self, q: np.ndarray, base_pos: np.ndarray, com_yaw: np.ndarray, feet: FeetTrajectories) -> None:
        """The ``:armparameters`` swing in the walking frame, scaled down to stay within the joint limits.

        The long steps of a step over swing the arms farther than walking does; a
        constant scale (not a clip, whose kink would jolt the multibody ZMP) keeps
        each arm ``ARM_ROOM`` inside its limits.
        """
        sw = self.robot.arm_swing
        if not self.swing_gain or sw is None:
            return
        n = q.shape[0]
        Rz_t = np.swapaxes(yaw_to_matrix(com_yaw), 1, 2)
        lo, hi = self.robot.model.lowerPositionLimit, self.robot.model.upperPositionLimit
        for side in SIDES:
            rel = feet.side(side).position[:n] - base_pos
            ahead = np.einsum("nij,nj->ni", Rz_t, rel)[:, 0] - self.foot_ahead0[side]
            i = sw.q_idx[side]
            dq = arm_swing_angles(self.swing_gain, ahead, sw.dx_dq[side])
            room_up, room_down = hi[i] - ARM_ROOM - q[:, i], q[:, i] - lo[i] - ARM_ROOM
            need = np.where(dq > 0, dq / np.maximum(room_up, 1e-9), -dq / np.maximum(room_down, 1e-9))
            q[:, i] += dq / max(1.0, float(need.max(initial=0.0)))

    def realize(self, com: np.ndarray, com_yaw: np.ndarray, feet: FeetTrajectories, time: np.ndarray) -> Posture:
        psi = waist_yaw_profile(feet, self.obstacle, com.shape[0], self.waist_yaw)
        pos, rot = self.base_poses(com, com_yaw)
        posture = self.realize_at(pos, yaw_to_matrix(psi) @ rot, com_yaw, feet, time)  # the waist yawed by psi
        q = posture.q.copy()  # (the realized posture stays as it was)
        if self.torso_yaw is not None:
            q[:, self.torso_yaw] = self.q_ref[self.torso_yaw] - psi
        self.arm_swing(q, q[:, :3], com_yaw, feet)
        self.check_limits(q, time)
        return replace(posture, q=q)

    def check_limits(self, q: np.ndarray, time: np.ndarray) -> None:
        try:
            super().check_limits(q, time)
        except JointLimitExceeded as exc:
            hip_yaws = {self.robot.legs[s].joint_names[0] for s in SIDES}
            if self.waist_yaw and exc.joint in hip_yaws:
                raise JointLimitExceeded(f"{exc}; the waist yaw of the step over (:stepoverwaistyaw "
                                         f"{math.degrees(self.waist_yaw):g}) turns the hips: lower it",
                                         exc.joint) from None
            raise
