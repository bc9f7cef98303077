"""Figure 2, the top view: footprints, double-support polygons, ZMP and CoM paths."""

from __future__ import annotations

import numpy as np

from hwpg_cli.geometry.polygons import convex_hull, placed_rectangle
from hwpg_cli.plot.style import COLORS, legend, suptitle


def sole_corners(position: np.ndarray, yaw: float, sole: tuple[float, float, float, float]) -> np.ndarray:
    """The four corners (4, 2) of a sole rectangle placed at ``position`` with ``yaw`` [m]."""
    return placed_rectangle(float(position[0]), float(position[1]), float(yaw), sole)


def double_support_pairs(fs) -> list[tuple[int, int]]:
    """Pairs (left step, right step) of footsteps that stand at the same time."""
    pairs = []
    for i in np.flatnonzero(fs.side > 0):
        for j in np.flatnonzero(fs.side < 0):
            a = max(fs.t_land[i], fs.t_land[j])
            b = min(fs.t_liftoff[i], fs.t_liftoff[j])
            if np.isfinite(a) and np.isfinite(b) and b - a > 1e-9:
                pairs.append((int(i), int(j)))
    return pairs


def draw_top_view(fig, data, ax=None, numbers: bool = True) -> list[str]:
    """Footprints (numbered in order), double-support polygons, ZMP reference, multibody ZMP, CoM.

    And what a plan has besides: the obstacle's footprint (step-over plans), the QP's
    constraint polygons (PBW plans).
    """
    notes = []
    own = ax is None
    if own:
        ax = fig.subplots(1, 1)
    fs = data.footsteps
    if fs.sole is None:
        notes.append("no sole rectangle in /footsteps (footprints drawn as points)")
        for side, code in (("left", 1), ("right", -1)):
            m = fs.side == code
            ax.plot(fs.position[m, 0], fs.position[m, 1], "s", color=COLORS[side], label=f"{side} footstep")
    else:
        _draw_footprints(ax, fs, numbers)
    _draw_plan_shapes(ax, data)
    label = "ZMP reference" + (" (planned by the QP)" if data.pbw_polygons else "")
    ax.plot(data.zmp_ref[:, 0], data.zmp_ref[:, 1], color=COLORS["zmp_ref"], lw=1.6, label=label, zorder=3)
    if data.zmp_mb is not None:
        ax.plot(data.zmp_mb[:, 0], data.zmp_mb[:, 1], color=COLORS["zmp_mb"], lw=0.9, label="multibody ZMP",
                zorder=4)
    elif own:
        notes.append("no multibody ZMP (point-mass plan)" if not data.multibody else "no /zmp/multibody")
    ax.plot(data.com[:, 0], data.com[:, 1], color=COLORS["com"], lw=1.8, label="CoM", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if own:
        ax.set_title("top view (footprints numbered in order; world frame)")
        legend(ax, loc="best")
        suptitle(fig, data, "footprints, support polygons, ZMP and CoM")
    return notes


def _draw_footprints(ax, fs, numbers: bool) -> None:
    """The double-support polygons, then each footprint (numbered in the heel half when ``numbers``)."""
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Polygon

    for n, (i, j) in enumerate(double_support_pairs(fs)):
        hull = convex_hull(np.vstack([sole_corners(fs.position[i], fs.yaw[i], fs.sole),
                                      sole_corners(fs.position[j], fs.yaw[j], fs.sole)]))
        ax.add_patch(Polygon(hull, closed=True, facecolor=(0.5, 0.5, 0.5, 0.07), edgecolor=(0.3, 0.3, 0.3, 0.7),
                             lw=0.8, ls="--", label="double-support polygon" if n == 0 else None, zorder=1))
    labelled = set()
    for k in range(fs.position.shape[0]):
        side = "left" if fs.side[k] > 0 else "right"
        corners = sole_corners(fs.position[k], fs.yaw[k], fs.sole)
        ax.add_patch(Polygon(corners, closed=True, facecolor=to_rgba(COLORS[side], 0.10),
                             edgecolor=COLORS[side], lw=1.4,
                             label=f"{side} footprint" if side not in labelled else None, zorder=2))
        labelled.add(side)
        if numbers:  # in the heel half, clear of the ZMP that sits near the sole frame
            heel = 0.5 * (corners[0] + corners[3]) * 0.7 + corners.mean(axis=0) * 0.3
            ax.annotate(str(k + 1), heel, ha="center", va="center", fontsize="small", color=COLORS[side],
                        fontweight="bold", zorder=6)


def _draw_plan_shapes(ax, data) -> None:
    """The PBW QP's constraint polygons and the obstacles' footprints, when the plan has them."""
    from matplotlib.patches import Polygon

    for n, poly in enumerate(data.pbw_polygons or ()):
        ax.add_patch(Polygon(poly, closed=True, fill=False, edgecolor=COLORS["zmp_ref"], lw=0.6, ls=":",
                             label="PBW constraint polygon" if n == 0 else None, zorder=2))
    for n, box in enumerate(data.obstacles if data.obstacles is not None else ()):
        ax.add_patch(Polygon(box[:4, :2], closed=True, facecolor=(0.35, 0.25, 0.15, 0.35), hatch="//",
                             edgecolor=(0.35, 0.25, 0.15), lw=1.2,
                             label=f"obstacle ({box[4:, 2].max() - box[:4, 2].min():.2f} m high)" if n == 0
                             else None, zorder=1))
