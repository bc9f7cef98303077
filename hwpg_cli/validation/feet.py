"""The feet: stance sole still, soles never below the ground, joints that put the soles on ``/feet``.

Each check follows the corners of the sole rectangle (``/footsteps``
attributes), not only the sole frame's origin: a corner moves when the sole
turns, so one number covers translation and rotation. A foot with a passive toe
joint (the toe gait) is followed by its heel, toe-joint and toe-tip corners,
the toe segment turned by ``toe_angle``: on its toes its heel is in the air, and
only the toe must stay still (:meth:`CheckContext.foot_points`).
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.geometry.polygons import world_corners
from hwpg_cli.robot.robot_file import SIDES
from hwpg_cli.validation.base import register_check
from hwpg_cli.validation.context import CheckContext, ModelUnavailable
from hwpg_cli.validation.report import CheckResult

SLIDE, SLIDE_TITLE = "stance_sliding", "stance foot still while in contact"
GROUND, GROUND_TITLE = "foot_clearance", "feet never below the ground"
TRACK, TRACK_TITLE = "feet_tracking", "joints put the soles where /feet says"


def _local_corners(ctx: CheckContext) -> np.ndarray:
    local = ctx.sole_corners_local()
    return local if local is not None else np.zeros((1, 3))


def _corners(ctx: CheckContext, side: str) -> np.ndarray:
    f = ctx.foot(side)
    return world_corners(f.position, f.rotation, _local_corners(ctx))


def _worst(series: np.ndarray, largest: bool) -> tuple[int, int, float]:
    idx = np.argmax(series) if largest else np.argmin(series)
    k, s = np.unravel_index(int(idx), series.shape)
    return int(k), int(s), float(series[k, s])


def _points(ctx: CheckContext, side: str) -> tuple[np.ndarray, np.ndarray]:
    pts = ctx.foot_points(side)
    if pts is not None:
        return pts
    f = ctx.foot(side)
    return f.position[:, None, :], np.ones((ctx.n, 1), dtype=bool)


@register_check(SLIDE, SLIDE_TITLE)
def check_stance_sliding(ctx: CheckContext) -> CheckResult:
    disp = np.zeros((ctx.n, 2))
    for i, side in enumerate(SIDES):
        contact = ctx.foot(side).contact
        if not contact.any():
            continue
        c, bears = _points(ctx, side)
        start = contact & ~np.r_[False, contact[:-1]]  # first sample of each contact phase
        ref = np.maximum.accumulate(np.where(start, np.arange(ctx.n), 0))
        d = np.where(bears, np.linalg.norm(c - c[ref], axis=2), 0.0).max(axis=1)
        disp[:, i] = np.where(contact, d, 0.0)
    k, s, worst = _worst(disp, largest=True)
    thr = ctx.thresholds.sliding
    if worst > thr:
        n_bad = int((disp > thr).sum())
        msg = (f"the {SIDES[s]} sole moved {worst * 1e3:.3f} mm while in contact, at t = {ctx.at(k):.3f} s "
               f"(<= {thr * 1e3:g} mm); {n_bad} samples")
    else:
        msg = f"largest motion of a sole corner in contact {worst * 1e3:.2g} mm (<= {thr * 1e3:g} mm)"
    return CheckResult.measured(SLIDE, SLIDE_TITLE, value=worst, units="m", comparison="<=", threshold=thr,
                                time=ctx.at(k), message=msg, series=disp, columns=SIDES,
                                quantity="distance a bearing sole corner moved since the foot's contact began "
                                         "(0 out of contact)")


@register_check(GROUND, GROUND_TITLE)
def check_foot_clearance(ctx: CheckContext) -> CheckResult:
    low = np.stack([_points(ctx, s)[0][:, :, 2].min(axis=1) for s in SIDES], axis=1)  # (N, 2)
    contact = np.stack([ctx.foot(s).contact for s in SIDES], axis=1)
    k, s, worst = _worst(low, largest=False)
    thr = -ctx.thresholds.ground
    swing = np.where(contact, np.inf, low)
    parts = []
    if worst < thr:
        phase = "support" if contact[k, s] else "swing"
        parts.append(f"the {SIDES[s]} sole is {-worst * 1e3:.2f} mm below the ground at t = {ctx.at(k):.3f} s "
                     f"({phase}); {int((low < thr).sum())} samples")
    else:
        parts.append(f"lowest sole corner z = {worst * 1e3:.2g} mm (>= {thr * 1e3:g} mm)")
    if np.isfinite(swing).any():
        ks, ss, ws = _worst(swing, largest=False)
        parts.append(f"in swing {ws * 1e3:.2g} mm ({SIDES[ss]}, t = {ctx.at(ks):.3f} s)")
    return CheckResult.measured(GROUND, GROUND_TITLE, value=worst, units="m", comparison=">=", threshold=thr,
                                time=ctx.at(k), message="; ".join(parts), series=low, columns=SIDES,
                                quantity="height of the lowest sole corner above the ground (z = 0)")


@register_check(TRACK, TRACK_TITLE, needs_model=True)
def check_feet_tracking(ctx: CheckContext) -> CheckResult:
    if not ctx.multibody:
        return CheckResult.skipped(TRACK, TRACK_TITLE, "point-mass plan: no joints")
    try:
        kin = ctx.kinematics()
    except ModelUnavailable as exc:
        return CheckResult.skipped(TRACK, TRACK_TITLE, str(exc))
    local = _local_corners(ctx)
    err = np.zeros((ctx.n, 2))
    for i, side in enumerate(SIDES):
        f = ctx.foot(side)
        for c in range(local.shape[0]):  # corner by corner: no (N, corners, 3) temporaries on long walks
            fk = world_corners(kin.sole_position[side], kin.sole_rotation[side], local[c:c + 1])
            np.maximum(err[:, i], np.linalg.norm(fk - world_corners(f.position, f.rotation, local[c:c + 1]),
                                                 axis=2)[:, 0], out=err[:, i])
    k, s, worst = _worst(err, largest=True)
    thr = ctx.thresholds.feet_tracking
    msg = (f"forward kinematics of /joints/q puts a {SIDES[s]} sole corner {worst * 1e3:.3g} mm from /feet "
           f"at t = {ctx.at(k):.3f} s (<= {thr * 1e3:g} mm)")
    return CheckResult.measured(TRACK, TRACK_TITLE, value=worst, units="m", comparison="<=", threshold=thr,
                                time=ctx.at(k), message=msg, series=err, columns=SIDES,
                                quantity="distance between a sole corner of the forward kinematics of /joints/q "
                                         "and the same corner of /feet")
