"""Figures against time: CoM/ZMP/feet along x and y, foot heights, multibody ZMP error."""

from __future__ import annotations

import numpy as np

from hwpg_cli.geometry.polygons import convex_hull, signed_distance
from hwpg_cli.plot.style import COLORS, legend, rms, shade_support, support_phases, suptitle

MM = 1e3


def draw_com_zmp_xy(fig, data) -> list[str]:
    """Figure 1: x(t) and y(t) of the CoM, ZMP reference, multibody ZMP and both feet."""
    notes = []
    axes = fig.subplots(2, 1, sharex=True)
    phases = support_phases(data)
    t = data.time
    if data.zmp_mb is None:
        notes.append("no multibody ZMP (point-mass plan)" if not data.multibody else "no /zmp/multibody")
    if data.zmp_mb_stage1 is None and data.zmp_mb is not None:
        notes.append("no stage-1 multibody ZMP (one-stage plan)")
    for i, (ax, axis) in enumerate(zip(axes, "xy")):
        shade_support(ax, phases)
        ax.plot(t, data.feet["left"][:, i], color=COLORS["left"], lw=1.0, alpha=0.8, label="left foot")
        ax.plot(t, data.feet["right"][:, i], color=COLORS["right"], lw=1.0, alpha=0.8, label="right foot")
        ax.plot(t, data.zmp_ref[:, i], color=COLORS["zmp_ref"], lw=1.6, label="ZMP reference")
        if data.zmp_mb_stage1 is not None:
            ax.plot(t, data.zmp_mb_stage1[:, i], color=COLORS["zmp_mb1"], lw=0.9, ls="--",
                    label="multibody ZMP, stage 1")
        if data.zmp_mb is not None:
            ax.plot(t, data.zmp_mb[:, i], color=COLORS["zmp_mb"], lw=1.0,
                    label="multibody ZMP" + (", final" if data.zmp_mb_stage1 is not None else ""))
        ax.plot(t, data.com[:, i], color=COLORS["com"], lw=1.8, label="CoM")
        ax.set_ylabel(f"{axis} [m]")
        ax.set_title(f"along {axis}")
        legend(ax, loc="upper left", ncols=2 if i == 0 else 1)
    axes[-1].set_xlabel("time [s]")
    suptitle(fig, data, "CoM, ZMP and feet along x and y")
    return notes


def draw_feet(fig, data) -> list[str]:
    """Figure 3: foot heights z(t), and the sole pitch when ``:omega`` ≠ 0."""
    notes: list[str] = []
    pitched = data.pitch is not None and any(np.nanmax(np.abs(p)) > 1e-9 for p in data.pitch.values())
    axes = fig.subplots(2 if pitched else 1, 1, sharex=True, squeeze=False)[:, 0]
    phases = support_phases(data)
    t = data.time
    ax = axes[0]
    shade_support(ax, phases)
    for side in ("left", "right"):
        ax.plot(t, data.feet[side][:, 2] * MM, color=COLORS[side], lw=1.5, label=f"{side} sole height")
    for n, box in enumerate(data.obstacles if data.obstacles is not None else ()):
        # the obstacle's top, while a sole frame is over its footprint
        top = box[4:, 2].max()
        footprint = convex_hull(box[:4, :2])
        over = np.zeros(t.shape[0], dtype=bool)
        for side in ("left", "right"):
            over |= signed_distance(footprint, data.feet[side][:, :2]) >= 0.0
        ax.fill_between(t, 0.0, top * MM, where=over, step="mid", facecolor=(0.35, 0.25, 0.15, 0.25),
                        hatch="//", edgecolor=(0.35, 0.25, 0.15, 0.6), lw=0.0,
                        label="obstacle (a sole above it)" if n == 0 else None)
        ax.axhline(top * MM, color=(0.35, 0.25, 0.15), lw=0.8, ls="--",
                   label=f"obstacle top, {top:.2f} m" if n == 0 else None)
    ax.set_ylabel("z [mm]")
    ax.set_title("sole frame heights")
    legend(ax, loc="upper left")
    if pitched:
        ax = axes[1]
        shade_support(ax, phases)
        for side in ("left", "right"):
            ax.plot(t, np.degrees(data.pitch[side]), color=COLORS[side], lw=1.5, label=f"{side} sole pitch")
        ax.set_ylabel("pitch [deg]")
        ax.set_title("sole pitch (toe / heel rotation)")
        legend(ax, loc="upper left")
    axes[-1].set_xlabel("time [s]")
    suptitle(fig, data, "foot heights" + (" and pitch" if pitched else ""))
    return notes


def draw_zmp_error(fig, data) -> list[str]:
    """Figure 4: |ZMP_mb − ZMP_ref| before and after the second stage, max and RMS in the legend."""
    notes = []
    ax = fig.subplots(1, 1)
    shade_support(ax, support_phases(data))
    t = data.time
    curves = []
    if data.zmp_mb_stage1 is not None:
        curves.append(("stage 1 (before the second stage)", data.zmp_mb_stage1, COLORS["zmp_mb1"]))
    else:
        notes.append("no stage-1 multibody ZMP (one-stage plan)")
    curves.append(("final (after the second stage)" if data.zmp_mb_stage1 is not None else "final",
                   data.zmp_mb, COLORS["zmp_mb"]))
    for label, zmp, color in curves:
        err = np.linalg.norm(zmp - data.zmp_ref, axis=1) * MM
        ax.plot(t, err, color=color, lw=1.3,
                label=f"{label}: max {np.nanmax(err):.1f} mm, RMS {rms(err):.1f} mm")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("|ZMP$_{mb}$ − ZMP$_{ref}$| [mm]")
    ax.set_ylim(bottom=0)
    ax.set_title("distance between the multibody ZMP of the whole-body motion and the ZMP reference")
    legend(ax, loc="upper left")
    suptitle(fig, data, "multibody ZMP error")
    return notes
