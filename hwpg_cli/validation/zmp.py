"""The ZMP inside the support polygon (the convex hull of the soles in contact)."""

from __future__ import annotations

import numpy as np

from hwpg_cli.dynamics.batched import chunks
from hwpg_cli.geometry.polygons import HULL_DECIMALS, HULL_TOLERANCE, PolygonSet, convex_hull, signed_distance
from hwpg_cli.robot.robot_file import SIDES
from hwpg_cli.validation.base import register_check
from hwpg_cli.validation.context import CheckContext
from hwpg_cli.validation.report import CheckResult

NAME, TITLE = "zmp_support", "ZMP inside the support polygon"
#: samples after a lift-off during which jrl-walkgen's smoothed ZMP reference may still
#: lie under the lifted foot with a 20 ms double support (docs/differences.md)
LIFTOFF_LAG_SAMPLES = 3
#: samples per chunk of the vectorised margins (bounded memory on long walks)
_CHUNK = 16384


def zmp_source(ctx: CheckContext) -> str:
    """The ZMP that is checked: the multibody one when the file has it, else the reference."""
    return "zmp/multibody" if ctx.has("zmp/multibody") else "zmp/reference"


def _points(ctx: CheckContext, side: str) -> tuple[np.ndarray, np.ndarray]:
    pts = ctx.foot_points(side)
    if pts is None:  # the callers check the sole rectangle first
        raise ValueError("support_margins needs the sole rectangle of /footsteps")
    return pts


def support_margins(ctx: CheckContext, zmps: list[np.ndarray]) -> list[np.ndarray]:
    """(N,) signed distance [m] of each (N, 2) ZMP to the support polygon (> 0 inside, NaN: no support).

    The polygon is the convex hull of the bearing corners (:meth:`CheckContext.foot_points`:
    the sole rectangle of the ``/footsteps`` attributes, or the toe area of a foot on its
    toes) of the feet in contact, placed by ``/feet``; it is built once per support phase.
    """
    parts = [_points(ctx, s) for s in SIDES]
    corners = np.concatenate([p[0][:, :, :2] for p in parts], axis=1)  # (N, P, 2)
    mask = np.concatenate([p[1] & ctx.foot(s).contact[:, None] for s, p in zip(SIDES, parts)], axis=1)
    out = [np.full(ctx.n, np.nan) for _ in zmps]
    starts = np.flatnonzero(_changes(corners, mask))
    ends = np.append(starts[1:], ctx.n)
    hulls = _hulls(corners[starts], mask[starts])
    polygons = [i for i, h in hulls.items() if h.shape[0] >= 3]
    for i, h in hulls.items():  # a point or a segment (no inside): rare, phase by phase
        if h.shape[0] < 3:
            for z, o in zip(zmps, out):
                o[starts[i]:ends[i]] = signed_distance(h, z[starts[i]:ends[i]])
    if polygons:
        rows = np.concatenate([np.arange(starts[i], ends[i]) for i in polygons])
        shapes = PolygonSet.of([hulls[i] for i in polygons])
        which = np.repeat(np.arange(len(polygons)), ends[polygons] - starts[polygons])
        for z, o in zip(zmps, out):
            o[rows] = shapes.distances(which, z[rows])
    return out


def _changes(corners: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(N,) bool: a new polygon starts at the sample (the contacts or a corner in contact
    changed), in chunks (bounded temporaries on long walks)."""
    change = np.ones(corners.shape[0], dtype=bool)
    for c in chunks(corners.shape[0] - 1, _CHUNK):
        a, b = slice(c.start, c.stop), slice(c.start + 1, c.stop + 1)
        key0 = np.where(mask[a, :, None], corners[a], np.nan)
        key1 = np.where(mask[b, :, None], corners[b], np.nan)
        change[b] = ~np.all((key1 == key0) | (np.isnan(key1) & np.isnan(key0)), axis=(1, 2))
    return change


def _hulls(corners: np.ndarray, mask: np.ndarray) -> dict[int, np.ndarray]:
    """The convex hull of each support phase's points (phase → hull, phases with points only):
    four points turning left at every corner (one sole's rectangle) are their own hull, in the
    same counter-clockwise order (the same edges as :func:`convex_hull`'s, which rounds the
    points alike), tested for all such phases at once; the others go through :func:`convex_hull`."""
    four = np.flatnonzero(mask.sum(axis=1) == 4)
    pts = np.round(corners[four][mask[four]].reshape(-1, 4, 2), HULL_DECIMALS)
    E = pts[:, _NEXT] - pts
    F = E[:, _NEXT]
    turns = (E[..., 0] * F[..., 1] - E[..., 1] * F[..., 0] > HULL_TOLERANCE).all(axis=1)
    out = {int(i): p for i, p, ok in zip(four, pts, turns) if ok}
    for i in np.flatnonzero(mask.any(axis=1)).tolist():
        if i not in out:
            out[i] = convex_hull(corners[i][mask[i]])
    return dict(sorted(out.items()))


_NEXT = np.array([1, 2, 3, 0])  # the next corner of a quadrilateral (np.roll by −1, without its cost)


def samples_after_liftoff(ctx: CheckContext, lag: int = LIFTOFF_LAG_SAMPLES) -> np.ndarray:
    """(N,) bool: the sample is one of the first ``lag`` samples after a foot left the ground."""
    out = np.zeros(ctx.n, dtype=bool)
    for s in SIDES:
        c = ctx.foot(s).contact.astype(int)
        lifts = np.flatnonzero(np.diff(c) < 0) + 1  # first sample out of contact
        for k in lifts:
            out[k:k + lag] = True
    return out


@register_check(NAME, TITLE)
def check_zmp_support(ctx: CheckContext) -> CheckResult:
    if ctx.sole_rectangle() is None:
        return CheckResult.skipped(NAME, TITLE, "no sole rectangle in the /footsteps attributes")
    source = zmp_source(ctx)
    what = "multibody ZMP" if source == "zmp/multibody" else "ZMP reference"
    zmps = [np.asarray(ctx[source], dtype=float)[:, :2]]
    if source != "zmp/reference" and ctx.has("zmp/reference"):
        zmps.append(np.asarray(ctx["zmp/reference"], dtype=float)[:, :2])
    margins = support_margins(ctx, zmps)
    m = margins[0]
    thr = ctx.thresholds.zmp_margin
    no_support = np.isnan(m)
    finite = np.where(no_support, np.inf, m)
    k = int(np.argmin(finite))
    worst = float(finite[k]) if np.isfinite(finite[k]) else float("nan")
    outside = finite < thr
    parts = [f"{what} margin {worst * 1e3:.1f} mm at t = {ctx.at(k):.3f} s (>= {thr * 1e3:g} mm)"]
    if outside.any():
        n_out = int(outside.sum())
        lag = int((outside & samples_after_liftoff(ctx)).sum())
        parts.append(f"outside at {n_out} samples, {lag} of them within {LIFTOFF_LAG_SAMPLES} samples after a "
                     f"lift-off" + (" (the smoothed ZMP reference trails a short double support, "
                                    "docs/differences.md)" if lag == n_out else ""))
    else:
        parts.append("inside at every sample")
    if no_support.any():
        parts.append(f"no foot in contact at {int(no_support.sum())} samples "
                     f"(first t = {ctx.at(int(np.argmax(no_support))):.3f} s)")
    if len(margins) > 1:
        r = np.where(np.isnan(margins[1]), np.inf, margins[1])
        parts.append(f"ZMP reference margin {r.min() * 1e3:.1f} mm at t = {ctx.at(int(np.argmin(r))):.3f} s")
    return CheckResult.measured(
        NAME, TITLE, value=worst, units="m", comparison=">=", threshold=thr, time=ctx.at(k),
        message="; ".join(parts), series=m, extra_failure=bool(no_support.any()),
        quantity=f"signed distance of /{source} to the edge of the support polygon (> 0 inside; NaN: no foot "
                 "in contact)")
