"""Joint positions and velocities within the model's limits (``/joints/limits``)."""

from __future__ import annotations

import numpy as np

from hwpg_cli.validation.base import register_check
from hwpg_cli.validation.context import CheckContext
from hwpg_cli.validation.report import CheckResult

POS, POS_TITLE = "joint_limits", "joint positions within the limits"
VEL, VEL_TITLE = "joint_velocities", "joint velocities within the limits"
#: a limit this large (pinocchio's default for an unbounded joint) is no limit
UNBOUNDED = 1e10
#: a joint whose range over the plan is below this does not move [rad]
STILL = 1e-12


def _names(ctx: CheckContext, count: int, offset: int) -> list[str]:
    """Names of the ``count`` configuration (or velocity) entries after the free flyer."""
    names = ctx.joint_names()[1:]
    return names if len(names) == count else [f"{'q' if offset == 7 else 'v'}[{offset + i}]" for i in range(count)]


@register_check(POS, POS_TITLE)
def check_joint_limits(ctx: CheckContext) -> CheckResult:
    if not ctx.multibody:
        return CheckResult.skipped(POS, POS_TITLE, "point-mass plan: no joints")
    if not ctx.has("joints/limits/lower", "joints/limits/upper"):
        return CheckResult.skipped(POS, POS_TITLE, "the file has no /joints/limits")
    q = np.asarray(ctx["joints/q"], dtype=float)[:, 7:]
    lo = np.asarray(ctx["joints/limits/lower"], dtype=float)
    up = np.asarray(ctx["joints/limits/upper"], dtype=float)
    names = _names(ctx, q.shape[1], 7)
    bounded_lo = np.isfinite(lo) & (np.abs(lo) < UNBOUNDED)
    bounded_up = np.isfinite(up) & (np.abs(up) < UNBOUNDED)
    margin = np.minimum(np.where(bounded_lo, q - lo, np.inf), np.where(bounded_up, up - q, np.inf))  # (N, nj)
    tol = ctx.thresholds.joint_position_tolerance
    if not np.isfinite(margin).any():
        return CheckResult.skipped(POS, POS_TITLE, "no joint has a position limit")
    per_sample = margin.min(axis=1)
    k, j = np.unravel_index(int(np.argmin(margin)), margin.shape)
    worst = float(margin[k, j])
    moving = (q.max(axis=0) - q.min(axis=0)) > STILL
    at_limit = [names[i] for i in np.flatnonzero(~moving & (margin.min(axis=0) <= tol))]
    side = "lower" if bounded_lo[j] and q[k, j] - lo[j] <= up[j] - q[k, j] else "upper"
    if worst < -tol:
        msg = (f"{names[j]} {-worst:.4g} rad beyond its {side} limit at t = {ctx.at(int(k)):.3f} s "
               f"({q[k, j]:.4f} rad, limits [{lo[j]:.4f}, {up[j]:.4f}])")
        n_bad = int((margin < -tol).any(axis=0).sum())
        if n_bad > 1:
            msg += f"; {n_bad} joints beyond a limit"
    else:
        msg = f"worst margin {worst:.4g} rad ({names[j]}, {side} limit, t = {ctx.at(int(k)):.3f} s)"
        if moving.any():
            mm = np.where(moving[None, :], margin, np.inf)
            km, jm = np.unravel_index(int(np.argmin(mm)), mm.shape)
            if jm != j:
                msg += f"; of the moving joints {names[jm]} {mm[km, jm]:.4f} rad at t = {ctx.at(int(km)):.3f} s"
    if at_limit:
        msg += f"; on a limit and still, as in the reference pose: {', '.join(at_limit)}"
    return CheckResult.measured(POS, POS_TITLE, value=worst, units="rad", comparison=">=", threshold=-tol,
                                time=ctx.at(int(k)), message=msg, series=per_sample,
                                quantity="smallest distance of a joint to its position limit (< 0 beyond it)")


@register_check(VEL, VEL_TITLE)
def check_joint_velocities(ctx: CheckContext) -> CheckResult:
    if not ctx.multibody:
        return CheckResult.skipped(VEL, VEL_TITLE, "point-mass plan: no joints")
    if not ctx.has("joints/v", "joints/limits/velocity"):
        return CheckResult.skipped(VEL, VEL_TITLE, "the file has no /joints/v or /joints/limits/velocity")
    v = np.abs(np.asarray(ctx["joints/v"], dtype=float)[:, 6:])
    vmax = np.asarray(ctx["joints/limits/velocity"], dtype=float)
    bounded = np.isfinite(vmax) & (vmax > 0) & (vmax < UNBOUNDED)
    if not bounded.any():
        return CheckResult.skipped(VEL, VEL_TITLE, "no joint has a velocity limit")
    names = _names(ctx, v.shape[1], 6)
    margin = np.where(bounded[None, :], vmax[None, :] - v, np.inf)
    ratio = np.where(bounded[None, :], v / np.where(bounded, vmax, 1.0)[None, :], 0.0)
    k, j = np.unravel_index(int(np.argmin(margin)), margin.shape)
    kr, jr = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    thr = ctx.thresholds.joint_velocity_margin
    worst = float(margin[k, j])
    msg = (f"highest {ratio[kr, jr] * 100:.0f} % of a limit: {names[jr]} {v[kr, jr]:.3f} rad/s "
           f"(limit {vmax[jr]:g}) at t = {ctx.at(int(kr)):.3f} s")
    if worst < thr:
        n_bad = int((margin < thr).any(axis=0).sum())
        msg = (f"{names[j]} {v[k, j]:.3f} rad/s over its limit {vmax[j]:g} rad/s (by {v[k, j] - vmax[j]:.3f} "
               f"rad/s) at t = {ctx.at(int(k)):.3f} s") + (
            f"; {n_bad} joints over a limit" if n_bad > 1 else "")
    return CheckResult.measured(VEL, VEL_TITLE, value=worst, units="rad/s", comparison=">=", threshold=thr,
                                time=ctx.at(int(k)), message=msg, series=margin.min(axis=1),
                                quantity="smallest velocity limit minus |joint velocity| (< 0 over the limit)")
