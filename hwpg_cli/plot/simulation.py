"""Figure 6: the pybullet replay (``/simulation``) against the plan.

A wide top view over the whole width (its limits the walk's own, so a walk
along x fills it), x(t) and y(t), the vertical contact forces of both feet
against the robot's weight, and the trunk tilt against the fall threshold.
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.plot.style import COLORS, legend, shade_support, support_phases, suptitle
from hwpg_cli.plot.topview import draw_top_view


def _along(ax, data, i: int, axis: str) -> None:
    sim, t = data.simulation, data.time
    ax.plot(t, data.zmp_ref[:, i], color=COLORS["zmp_ref"], lw=1.4, label="planned ZMP (reference)")
    if sim.cop is not None:
        ax.plot(t, sim.cop[:, i], color=COLORS["cop"], lw=0.8, alpha=0.85, label="simulated CoP")
    ax.plot(t, data.com[:, i], color=COLORS["com"], lw=1.6, label="planned CoM")
    if sim.com is not None:
        ax.plot(t, sim.com[:, i], color=COLORS["com"], lw=1.2, ls="--", label="simulated CoM")
    if data.waist is not None:
        ax.plot(t, data.waist[:, i], color=COLORS["base"], lw=1.4, label="planned base")
    ax.plot(t, sim.base_position[:, i], color=COLORS["base"], lw=1.2, ls="--", label="simulated base")
    ax.set_ylabel(f"{axis} [m]")
    ax.set_title(f"along {axis}", fontsize="small")


def _forces(ax, data) -> None:
    sim = data.simulation
    total = np.zeros(data.n)
    for side in ("left", "right"):
        fz = sim.contact_force[side][:, 2]
        total = total + np.nan_to_num(fz)
        ax.plot(data.time, fz, color=COLORS[side], lw=1.1, label=f"{side} foot")
    ax.plot(data.time, np.where(sim.base_position[:, 0] == sim.base_position[:, 0], total, np.nan), color="0.2",
            lw=0.9, label="both feet")
    if np.isfinite(sim.weight):
        ax.axhline(abs(sim.weight), color="0.2", ls="--", lw=0.9, label=f"weight {abs(sim.weight):.0f} N")
    ax.set_ylabel("vertical contact force [N]")
    ax.set_title("ground reaction on the feet", fontsize="small")


def _tilt(ax, data) -> None:
    sim = data.simulation
    ax.plot(data.time, np.degrees(sim.tilt), color=COLORS["base"], lw=1.2, label="trunk tilt")
    if np.isfinite(sim.fall_tilt):
        ax.axhline(np.degrees(sim.fall_tilt), color=COLORS["fall"], ls="--", lw=1.0,
                   label=f"fall threshold {np.degrees(sim.fall_tilt):.0f} deg")
    ax.set_ylabel("tilt [deg]")
    ax.set_title("trunk tilt: measured base z axis against the planned one", fontsize="small")


def _tight(ax, data) -> None:
    """Limits of the top view: what is drawn on it, 10 cm around."""
    sim = data.simulation
    pts = [data.com[:, :2], data.zmp_ref, sim.base_position[:, :2], data.footsteps.position[:, :2]]
    xy = np.vstack([p[np.all(np.isfinite(p), axis=1)] for p in pts])
    lo, hi = xy.min(axis=0) - 0.1, xy.max(axis=0) + 0.1
    ax.dataLim.set_points(np.array([lo, hi]))  # only what the figure is about, not a fall's far points
    ax.margins(0)
    ax.set_aspect("equal", adjustable="datalim")  # equal scales; the panel's width is used, not emptied
    ax.autoscale_view()


def draw_simulation(fig, data) -> list[str]:
    """Top view, x(t), y(t), contact forces and trunk tilt: simulated against planned."""
    sim = data.simulation
    notes = []
    grid = fig.add_gridspec(3, 2, height_ratios=(1.1, 1.0, 1.0))
    ax_top = fig.add_subplot(grid[0, :])
    ax_x = fig.add_subplot(grid[1, 0])
    ax_y = fig.add_subplot(grid[1, 1], sharex=ax_x)
    ax_f = fig.add_subplot(grid[2, 0], sharex=ax_x)
    ax_t = fig.add_subplot(grid[2, 1], sharex=ax_x)
    phases = support_phases(data)
    for i, (ax, axis) in enumerate(((ax_x, "x"), (ax_y, "y"))):
        _along(ax, data, i, axis)
    if sim.contact_force is not None:
        _forces(ax_f, data)
    else:
        notes.append("no /simulation/contact_force_*")
    if sim.tilt is not None:
        _tilt(ax_t, data)
    else:
        notes.append("no /simulation/tilt")
    for ax in (ax_x, ax_y, ax_f, ax_t):
        shade_support(ax, phases)
        if np.isfinite(sim.fell_at):
            ax.axvline(sim.fell_at, color=COLORS["fall"], lw=1.2, ls=":", label="fall detected")
        legend(ax, loc="best", fontsize="x-small", ncols=2)
    for ax in (ax_f, ax_t):
        ax.set_xlabel("time [s]")
    if sim.cop is None:
        notes.append("no /simulation/cop")
    draw_top_view(fig, data, ax=ax_top, numbers=False)
    if sim.cop is not None:
        ax_top.plot(sim.cop[:, 0], sim.cop[:, 1], color=COLORS["cop"], lw=0.7, alpha=0.85, label="simulated CoP")
    ax_top.plot(sim.base_position[:, 0], sim.base_position[:, 1], color=COLORS["base"], lw=1.2, ls="--",
                label="simulated base")
    if data.waist is not None:
        ax_top.plot(data.waist[:, 0], data.waist[:, 1], color=COLORS["base"], lw=1.2, label="planned base")
    _tight(ax_top, data)
    ax_top.set_title("top view", fontsize="small")
    legend(ax_top, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize="x-small")
    verdict = sim.verdict + (f" at t = {sim.fell_at:.2f} s" if np.isfinite(sim.fell_at) else "")
    suptitle(fig, data, f"pybullet replay ({verdict}) against the plan")
    return notes
