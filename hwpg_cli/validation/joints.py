"""Joint positions and velocities within the model's limits (``/joints/limits``)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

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


@dataclass(frozen=True, eq=False)
class _Columns:
    """A per-sample quantity of every joint, reduced column by column (one joint at a time, so
    that a long walk needs no (N, joints) temporary): per joint its minimum [units], the sample
    of it, and the per-sample minimum over the joints."""

    low: np.ndarray
    at: np.ndarray
    per_sample: np.ndarray

    @classmethod
    def of(cls, n: int, columns: Iterator[np.ndarray | None]) -> _Columns:
        per_sample, low, at = np.full(n, np.inf), [], []
        for x in columns:
            k = 0 if x is None else int(np.argmin(x))
            low.append(np.inf if x is None else float(x[k]))
            at.append(k)
            if x is not None:
                np.minimum(per_sample, x, out=per_sample)
        return cls(np.array(low, dtype=float), np.array(at, dtype=int), per_sample)

    def worst(self, among: np.ndarray | None = None) -> tuple[int, int]:
        """(sample, joint) of the smallest value (of the joints ``among``), the first in (sample,
        joint) order as numpy's argmin of the whole (N, joints) array."""
        low = self.low if among is None else np.where(among, self.low, np.inf)
        ties = np.flatnonzero(low == low.min())
        j = int(ties[np.argmin(self.at[ties])])
        return int(self.at[j]), j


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
    if not (bounded_lo | bounded_up).any():
        return CheckResult.skipped(POS, POS_TITLE, "no joint has a position limit")
    margins = _Columns.of(q.shape[0], (_margin(q[:, i], lo[i] if bounded_lo[i] else None,
                                               up[i] if bounded_up[i] else None) for i in range(q.shape[1])))
    tol = ctx.thresholds.joint_position_tolerance
    k, j = margins.worst()
    worst = float(margins.low[j])
    moving = (q.max(axis=0) - q.min(axis=0)) > STILL
    at_limit = [names[i] for i in np.flatnonzero(~moving & (margins.low <= tol))]
    side = "lower" if bounded_lo[j] and q[k, j] - lo[j] <= up[j] - q[k, j] else "upper"
    if worst < -tol:
        msg = (f"{names[j]} {-worst:.4g} rad beyond its {side} limit at t = {ctx.at(int(k)):.3f} s "
               f"({q[k, j]:.4f} rad, limits [{lo[j]:.4f}, {up[j]:.4f}])")
        n_bad = int((margins.low < -tol).sum())
        if n_bad > 1:
            msg += f"; {n_bad} joints beyond a limit"
    else:
        msg = f"worst margin {worst:.4g} rad ({names[j]}, {side} limit, t = {ctx.at(int(k)):.3f} s)"
        if moving.any():
            km, jm = margins.worst(moving)
            if jm != j:
                msg += (f"; of the moving joints {names[jm]} {margins.low[jm]:.4f} rad at "
                        f"t = {ctx.at(int(km)):.3f} s")
    if at_limit:
        msg += f"; on a limit and still, as in the reference pose: {', '.join(at_limit)}"
    return CheckResult.measured(POS, POS_TITLE, value=worst, units="rad", comparison=">=", threshold=-tol,
                                time=ctx.at(int(k)), message=msg, series=margins.per_sample,
                                quantity="smallest distance of a joint to its position limit (< 0 beyond it)")


def _margin(q: np.ndarray, lo: float | None, up: float | None) -> np.ndarray | None:
    """(N,) distance of one joint's positions to its nearer limit [rad] (None: no limit)."""
    if lo is None:
        return None if up is None else up - q
    return q - lo if up is None else np.minimum(q - lo, up - q)


@register_check(VEL, VEL_TITLE)
def check_joint_velocities(ctx: CheckContext) -> CheckResult:
    if not ctx.multibody:
        return CheckResult.skipped(VEL, VEL_TITLE, "point-mass plan: no joints")
    if not ctx.has("joints/v", "joints/limits/velocity"):
        return CheckResult.skipped(VEL, VEL_TITLE, "the file has no /joints/v or /joints/limits/velocity")
    v = np.asarray(ctx["joints/v"], dtype=float)[:, 6:]
    vmax = np.asarray(ctx["joints/limits/velocity"], dtype=float)
    bounded = np.isfinite(vmax) & (vmax > 0) & (vmax < UNBOUNDED)
    if not bounded.any():
        return CheckResult.skipped(VEL, VEL_TITLE, "no joint has a velocity limit")
    names = _names(ctx, v.shape[1], 6)
    cols = range(v.shape[1])
    # column by column: a transposed copy of v would read faster, but it holds the whole walk twice
    margins = _Columns.of(v.shape[0], (vmax[i] - np.abs(v[:, i]) if bounded[i] else None for i in cols))
    ratios = _Columns.of(v.shape[0], (-(np.abs(v[:, i]) / vmax[i]) if bounded[i] else None for i in cols))
    k, j = margins.worst()
    kr, jr = ratios.worst(bounded)
    thr = ctx.thresholds.joint_velocity_margin
    worst = float(margins.low[j])
    msg = (f"highest {-ratios.low[jr] * 100:.0f} % of a limit: {names[jr]} {abs(v[kr, jr]):.3f} rad/s "
           f"(limit {vmax[jr]:g}) at t = {ctx.at(int(kr)):.3f} s")
    if worst < thr:
        n_bad = int((margins.low < thr).sum())
        msg = (f"{names[j]} {abs(v[k, j]):.3f} rad/s over its limit {vmax[j]:g} rad/s (by "
               f"{abs(v[k, j]) - vmax[j]:.3f} rad/s) at t = {ctx.at(int(k)):.3f} s") + (
            f"; {n_bad} joints over a limit" if n_bad > 1 else "")
    return CheckResult.measured(VEL, VEL_TITLE, value=worst, units="rad/s", comparison=">=", threshold=thr,
                                time=ctx.at(int(k)), message=msg, series=margins.per_sample,
                                quantity="smallest velocity limit minus |joint velocity| (< 0 over the limit)")
