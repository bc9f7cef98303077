"""The CoM height within the legs' reach: hip–ankle distance against the leg length.

The hip centre comes from the waist of ``/joints/q`` (the CoM binds it), the
ankle centre from the planned sole of ``/feet`` through the model's constant
ankle→sole placement; the leg length is thigh + shank of the model
(:class:`~hwpg_cli.posture.leg_ik.LegGeometry`: hip centre → knee axis → ankle
centre). A leg whose axes do not have that structure is measured from its first
to its last joint origin against the sum of its segments.
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.robot.robot_file import SIDES
from hwpg_cli.validation.base import register_check
from hwpg_cli.validation.context import CheckContext, ModelUnavailable
from hwpg_cli.validation.report import CheckResult

NAME, TITLE = "leg_reach", "CoM height within the legs' reach"


def _leg_points(ctx: CheckContext, robot, kin, side: str) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(N, 3) hip and ankle centres [m], the longest and shortest reachable distance [m]."""
    foot = ctx.foot(side)
    P, R = kin.parent_position[side], kin.parent_rotation[side]
    leg = robot.legs[side]
    from hwpg_cli.posture.leg_ik import leg_geometry

    g = leg_geometry(robot.model, leg.joint_names, leg.sole_frame_name)
    if g is not None:
        hip = P + _times(R, g.hip_center)
        ankle = foot.position - _times(foot.rotation, g.sole_rot.T @ g.sole_offset)
        return hip, ankle, g.thigh + g.shank, abs(g.thigh - g.shank)
    model = robot.model
    origins, M = [], None
    for jid in leg.joint_ids:
        M = model.jointPlacements[jid] if M is None else M * model.jointPlacements[jid]
        origins.append(M.translation.copy())
    length = float(sum(np.linalg.norm(b - a) for a, b in zip(origins, origins[1:])))
    hip = P + R @ origins[0]
    sole_in_last = model.frames[leg.sole_frame_id].placement
    last_rot = foot.rotation @ sole_in_last.rotation.T
    ankle = foot.position - last_rot @ sole_in_last.translation
    return hip, ankle, length, 0.0


def _times(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(N, 3, 3) · (3,) → (N, 3), column by column (a batched matmul of 3×3 matrices is slower)."""
    out = R[:, :, 0] * x[0]
    out += R[:, :, 1] * x[1]
    out += R[:, :, 2] * x[2]
    return out


@register_check(NAME, TITLE, needs_model=True)
def check_leg_reach(ctx: CheckContext) -> CheckResult:
    if not ctx.multibody:
        return CheckResult.skipped(NAME, TITLE, "point-mass plan: no legs")
    try:
        robot = ctx.robot()
        kin = ctx.kinematics()
    except ModelUnavailable as exc:
        return CheckResult.skipped(NAME, TITLE, str(exc))
    ratio = np.empty((ctx.n, 2))
    shortest = np.empty(2)
    lengths = np.empty(2)
    for i, side in enumerate(SIDES):
        hip, ankle, longest, short = _leg_points(ctx, robot, kin, side)
        d = np.linalg.norm(hip - ankle, axis=1)
        ratio[:, i] = d / longest
        shortest[i], lengths[i] = short / longest, longest
    idx = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    k, s = int(idx[0]), int(idx[1])
    worst = float(ratio[k, s])
    thr = ctx.thresholds.reach
    folded = ratio < shortest[None, :]
    msg = (f"hip–ankle distance at most {worst * 100:.1f} % of the leg length ({SIDES[s]}, "
           f"{worst * lengths[s]:.4f} of {lengths[s]:.4f} m, t = {ctx.at(k):.3f} s; <= {thr * 100:g} %); "
           f"least {ratio.min() * 100:.1f} %")
    if folded.any():
        kf = int(np.argmax(folded.any(axis=1)))
        msg += f"; closer than the folded leg allows at t = {ctx.at(kf):.3f} s"
    return CheckResult.measured(NAME, TITLE, value=worst, units="", comparison="<=", threshold=thr,
                                time=ctx.at(k), message=msg, series=ratio, columns=SIDES,
                                extra_failure=bool(folded.any()),
                                quantity="distance from the hip centre (waist of /joints/q) to the ankle centre "
                                         "(sole of /feet) over the leg length")
