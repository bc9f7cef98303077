"""Posture with the waist rigidly bound to the CoM (jrl-walkgen's ComAndFootRealizationByGeometry).

The free flyer keeps the offset from the CoM that it has in the reference pose,
turned by the CoM yaw; the legs follow the sole trajectories exactly by
inverse kinematics (closed form where the legs' axes allow it, damped Newton
otherwise); the arms swing by the ``:armparameters`` heuristic; every other
joint stays at the reference pose. Unreachable feet and joint-limit violations
reject the plan (exit 3) with the time, the joint and the amount.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable

import numpy as np

from hwpg_cli.core.context import StageContext, is_multibody
from hwpg_cli.dynamics.batched import chunks, rotate_fixed, times_fixed
from hwpg_cli.errors import JointLimitExceeded, OutOfReach
from hwpg_cli.feet.base import FeetTrajectories
from hwpg_cli.feet.pitch_limits import OmegaSetting, PitchLimitError, ankle_pitches, omega_refusal
from hwpg_cli.geometry.rotations import matrix_last_to_quat, quat_to_matrix, yaw_pitch_to_matrix_last
from hwpg_cli.posture.arm_swing import arm_swing_angles
from hwpg_cli.posture.base import Posture, register_posture_realizer
from hwpg_cli.posture.leg_ik import CHUNK, LegGeometry, leg_geometry, solve_leg_ik_last
from hwpg_cli.posture.newton_ik import LegChain, solve_leg_ik_along, why_unreachable
from hwpg_cli.robot.multibody import MultibodyRobot
from hwpg_cli.robot.robot_file import SIDES

NAME = "waist bound to the CoM"
LIMIT_TOLERANCE = 1e-9  # [rad] joints at a limit in the reference pose are not violations


#: robot → its legs' solvers (both stages and every candidate walk of a planner realize on one robot)
_SOLVERS: weakref.WeakKeyDictionary[MultibodyRobot, tuple[dict[str, LegGeometry], dict[str, LegChain]]] = \
    weakref.WeakKeyDictionary()


def leg_solvers(robot: MultibodyRobot) -> tuple[dict[str, LegGeometry], dict[str, LegChain]]:
    """The closed-form geometry of each leg that has its structure, and the numerical IK chain of the
    others (from the reference pose), once per robot: inspecting the model costs ~1 ms a leg."""
    hit = _SOLVERS.get(robot)
    if hit is None:
        legs: dict[str, LegGeometry] = {}
        chains: dict[str, LegChain] = {}
        for side in SIDES:
            leg = robot.legs[side]
            geometry = leg_geometry(robot.model, leg.joint_names, leg.sole_frame_name)
            if geometry is not None:
                legs[side] = geometry
            else:
                chains[side] = LegChain.from_model(robot.model, leg.joint_names, leg.sole_frame_id, robot.q_ref)
        hit = _SOLVERS[robot] = (legs, chains)
    return hit


@register_posture_realizer
class WaistBoundRealization:
    """Waist bound to the CoM, leg IK, arm swing, the rest at the reference pose."""

    name = NAME

    def __init__(self, robot: MultibodyRobot, arm_gain: float, com_reference: np.ndarray,
                 omega: OmegaSetting | None = None):
        """
        Args:
            robot: the multibody robot.
            arm_gain: ``:armparameters`` gain.
            com_reference: CoM of the reference pose [m]; the waist keeps its offset from it.
            omega: the script's ``:omega`` (None: 0), to which an ankle pitch past its limit is imputed.
        """
        self.robot = robot
        self.arm_gain = arm_gain
        self.omega = omega
        q0 = robot.q_ref
        self.q_ref = q0
        self.R_base_ref = quat_to_matrix(q0[3:7])
        self.offset = q0[:3] - com_reference  # waist − CoM in the reference pose (yaw 0)
        self.legs, self.chains = leg_solvers(robot)
        # The feet's forward offset from the waist in the reference pose (arm-swing origin).
        left, right = robot.sole_placements(q0)
        self.foot_ahead0 = {"left": left.translation[0] - q0[0], "right": right.translation[0] - q0[0]}

    @classmethod
    def from_context(cls, ctx: StageContext) -> WaistBoundRealization:
        robot = ctx.robot
        if not is_multibody(robot):  # the pipeline realizes postures of multibody robots only
            raise TypeError(f"{cls.__name__} needs a multibody robot, not a point mass")
        omega = None
        if ctx.params.omega != 0.0:
            omega = OmegaSetting(ctx.params.omega, ctx.state.where("omega"), tuple(ankle_pitches(robot)))
        return cls(robot, ctx.params.arm_gain, ctx.com_reference, omega)

    def base_poses(self, com: np.ndarray, com_yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The waist's (n, 3) positions [m] and (n, 3, 3) rotations for the CoM (n, 3) [m] and its yaw (n,) [rad]."""
        pos, rot = self._base_last(com, yaw_pitch_to_matrix_last(com_yaw))
        return pos.T, np.moveaxis(rot, -1, 0)

    def _base_last(self, com: np.ndarray, Rz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`base_poses` samples last, (3, n) and (3, 3, n), from the CoM's yaw rotations ``Rz`` (3, 3, n)."""
        return com.T + rotate_fixed(Rz, self.offset), times_fixed(Rz, self.R_base_ref)

    def realize(self, com: np.ndarray, com_yaw: np.ndarray, feet: FeetTrajectories, time: np.ndarray) -> Posture:
        def base(sl: slice) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            Rz = yaw_pitch_to_matrix_last(com_yaw[sl])
            return (*self._base_last(com[sl], Rz), Rz)

        return self._realize(base, com.shape[0], feet, time)

    def realize_at(self, base_pos: np.ndarray, base_rot: np.ndarray, com_yaw: np.ndarray, feet: FeetTrajectories,
                   time: np.ndarray) -> Posture:
        """The posture with the waist at (n, 3) ``base_pos`` [m] and (n, 3, 3) ``base_rot``, ``com_yaw`` [rad]
        the walking direction (the arm swing's frame)."""
        def base(sl: slice) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return (np.ascontiguousarray(base_pos[sl].T), np.ascontiguousarray(np.moveaxis(base_rot[sl], 0, -1)),
                    yaw_pitch_to_matrix_last(com_yaw[sl]))

        return self._realize(base, base_pos.shape[0], feet, time)

    def _realize(self, base: Callable[[slice], tuple[np.ndarray, np.ndarray, np.ndarray]], n: int,
                 feet: FeetTrajectories, time: np.ndarray) -> Posture:
        """The posture of ``n`` samples, realized by chunks of samples (their temporaries stay in cache);
        ``base(chunk)`` gives the waist poses samples last, (3, m) [m] and (3, 3, m), and the walking
        direction's yaw rotations (3, 3, m)."""
        q = np.repeat(self.q_ref[None, :], n, axis=0)
        reach, reachable = np.empty((n, 2)), np.ones((n, 2), dtype=bool)
        waist = (np.empty((3, n)), np.empty((3, 3, n))) if self.chains else None  # for the numerical IK
        for sl in chunks(n, CHUNK):
            pos, rot, Rz = base(sl)
            if waist is not None:
                waist[0][:, sl], waist[1][..., sl] = pos, rot
            self._realize_chunk(sl, q[sl], reach[sl], reachable[sl], pos, rot, Rz, feet)
        for i, side in enumerate(SIDES):
            ft = feet.side(side)
            if side in self.chains:
                assert waist is not None
                rot = np.moveaxis(yaw_pitch_to_matrix_last(ft.yaw[:n], ft.pitch[:n]), -1, 0)
                q[:, self.robot.legs[side].q_idx], reach[:, i] = self._numeric(
                    side, waist[0].T, np.moveaxis(waist[1], -1, 0), ft.position[:n], rot, time)
            elif not reachable[:, i].all():
                k = int(np.argmin(reachable[:, i]))
                length = self.legs[side].thigh + self.legs[side].shank
                raise OutOfReach(
                    f"the {side} foot is out of reach at t = {time[k]:.3f} s: hip–ankle distance "
                    f"{reach[k, i] * length:.5f} m, {reach[k, i] * 100:.2f} % of the leg length {length:.5f} m "
                    f"({reach_advice(ft.position[:n], q[:, :3], k)})", side)
        try:
            self.check_limits(q, time)
        except JointLimitExceeded as exc:
            refusal = self._omega_refusal(exc.joint, q, feet, time)
            if refusal is None:
                raise
            raise refusal from None
        return Posture(q=q, leg_reach=reach)

    def _realize_chunk(self, sl: slice, q: np.ndarray, reach: np.ndarray, reachable: np.ndarray, base_pos: np.ndarray,
                       base_rot: np.ndarray, Rz: np.ndarray, feet: FeetTrajectories) -> None:
        """Fill the chunk ``sl`` of the posture: ``q`` (m, nq) its rows (the reference pose), ``reach`` and
        ``reachable`` (m, 2) of the closed-form legs; the waist poses and yaw rotations as in :meth:`_realize`."""
        q[:, :3] = base_pos.T
        q[:, 3:7] = matrix_last_to_quat(base_rot)
        soles = {}
        for i, side in enumerate(SIDES):
            ft = feet.side(side)
            soles[side] = pos = np.ascontiguousarray(ft.position[sl].T)
            if side in self.legs:
                res = solve_leg_ik_last(self.legs[side], base_pos, base_rot, pos,
                                        yaw_pitch_to_matrix_last(ft.yaw[sl], ft.pitch[sl]))
                q[:, self.robot.legs[side].q_idx] = res.q
                reach[:, i], reachable[:, i] = res.reach, res.reachable
        if self.arm_gain and self.robot.arm_swing is not None:
            sw = self.robot.arm_swing
            for side in SIDES:
                rel = soles[side] - base_pos
                ahead = Rz[0, 0] * rel[0] + Rz[1, 0] * rel[1] + Rz[2, 0] * rel[2] - self.foot_ahead0[side]
                q[:, sw.q_idx[side]] += arm_swing_angles(self.arm_gain, ahead, sw.dx_dq[side])

    def _omega_refusal(self, joint: str, q: np.ndarray, feet: FeetTrajectories, time: np.ndarray
                       ) -> PitchLimitError | None:
        """``:omega``'s located refusal if ``joint`` (past a limit in ``q``) is an ankle pitch its feet turn."""
        if self.omega is None:
            return None
        for side in SIDES:
            leg = self.robot.legs[side]
            if joint in leg.joint_names:
                iq = leg.q_idx[leg.joint_names.index(joint)]
                return omega_refusal(self.omega, joint, q[:, iq], feet.side(side).pitch[: q.shape[0]], time)
        return None

    def _numeric(self, side: str, base_pos: np.ndarray, base_rot: np.ndarray, pos: np.ndarray, rot: np.ndarray,
                 time: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The numerical IK of a leg the closed form does not fit; reject the plan where it cannot reach."""
        chain = self.chains[side]
        res = solve_leg_ik_along(chain, base_pos, base_rot, pos, rot)
        if not res.converged.all():
            k = int(np.argmin(res.converged))
            raise OutOfReach(f"the {side} foot is out of reach at t = {time[k]:.3f} s: "
                             f"{why_unreachable(chain, res, k)} ({reach_advice(pos, base_pos, k)})", side)
        return res.q, res.reach

    def moving_joints(self) -> list[int]:
        """Configuration indices of the joints this realization moves."""
        idx = [i for side in SIDES for i in self.robot.legs[side].q_idx]
        if self.arm_gain and self.robot.arm_swing is not None:
            idx += list(self.robot.arm_swing.q_idx.values())
        return idx

    def check_limits(self, q: np.ndarray, time: np.ndarray) -> None:
        model = self.robot.model
        idx = np.array(self.moving_joints())
        lo, hi = model.lowerPositionLimit[idx], model.upperPositionLimit[idx]
        # the test below on the extremes first (the same verdict: rounding is monotonic), no (n, joints) temporaries
        q_min, q_max = column_extremes(q)
        if not ((q_min[idx] < lo - LIMIT_TOLERANCE).any() or (q_max[idx] - hi > LIMIT_TOLERANCE).any()):
            return
        below = lo - LIMIT_TOLERANCE - q[:, idx]
        above = q[:, idx] - hi - LIMIT_TOLERANCE
        worst = np.maximum(below, above)
        if (worst > 0).any():
            k, j = np.unravel_index(np.argmax(worst), worst.shape)
            name = model.names[_joint_of_q(model, idx[j])]
            which = "lower" if below[k, j] > above[k, j] else "upper"
            limit = lo[j] if which == "lower" else hi[j]
            raise JointLimitExceeded(
                f"joint {name} exceeds its {which} limit at t = {time[k]:.3f} s: {q[k, idx[j]]:.4f} rad against "
                f"{limit:.4f} rad (by {worst[k, j]:.4f} rad)", name)


def column_extremes(a: np.ndarray, rows: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """The least and the largest value of each column of (n, m) ``a``, NaN ignored (as comparisons do),
    reduced over blocks of ``rows`` rows at once: numpy's reduction along the first axis of a narrow array
    pays ~40 ns a row, 4x the values' cost."""
    n, m = a.shape
    k = n - n % rows
    blocks, rest = a[:k].reshape(-1, rows * m), a[k:]
    lo = np.fmin.reduce(np.fmin.reduce(blocks, axis=0, initial=np.inf).reshape(rows, m), axis=0)
    hi = np.fmax.reduce(np.fmax.reduce(blocks, axis=0, initial=-np.inf).reshape(rows, m), axis=0)
    return (np.fmin(lo, np.fmin.reduce(rest, axis=0, initial=np.inf)),
            np.fmax(hi, np.fmax.reduce(rest, axis=0, initial=-np.inf)))


def _joint_of_q(model, iq: int) -> int:
    for j in range(1, model.njoints):
        if model.joints[j].idx_q <= iq < model.joints[j].idx_q + model.joints[j].nq:
            return j
    return 0


def reach_advice(foot: np.ndarray, base: np.ndarray, k: int) -> str:
    """What to change when the foot at ``foot[k]`` [m] is out of reach of the waist at ``base[k]`` [m].

    The larger of the two ways the foot left its standing pose names the cause: its
    lift above its lowest height (the swing, :stepheight) or its horizontal distance
    from the waist (the steps).
    """
    lift = float(foot[k, 2] - np.min(foot[:, 2]))
    horizontal = float(np.hypot(*(foot[k, :2] - base[k, :2])))
    if lift > horizontal:
        return f"the swing foot is {lift:.2f} m up: lower :stepheight, or check the step sequence"
    return "lower :comheight, shorten the steps, or check the step sequence"
