"""Figure 6: the pybullet replay (``/simulation``) against the plan."""

from __future__ import annotations

import numpy as np

from hwpg_cli.plot.style import COLORS, legend, shade_support, support_phases, suptitle
from hwpg_cli.plot.topview import draw_top_view


def draw_simulation(fig, data) -> list[str]:
    """x(t), y(t) and top view: simulated base, CoM and CoP against the planned waist, CoM and ZMP."""
    sim = data.simulation
    notes = []
    grid = fig.add_gridspec(2, 2, width_ratios=(1.25, 1.0))
    ax_x = fig.add_subplot(grid[0, 0])
    ax_y = fig.add_subplot(grid[1, 0], sharex=ax_x)
    ax_top = fig.add_subplot(grid[:, 1])
    phases = support_phases(data)
    t = data.time
    for i, (ax, axis) in enumerate(((ax_x, "x"), (ax_y, "y"))):
        shade_support(ax, phases)
        ax.plot(t, data.zmp_ref[:, i], color=COLORS["zmp_ref"], lw=1.4, label="planned ZMP (reference)")
        if sim.cop is not None:
            ax.plot(t, sim.cop[:, i], color=COLORS["cop"], lw=0.8, alpha=0.85, label="simulated CoP")
        ax.plot(t, data.com[:, i], color=COLORS["com"], lw=1.6, label="planned CoM")
        if sim.com is not None:
            ax.plot(t, sim.com[:, i], color=COLORS["com"], lw=1.2, ls="--", label="simulated CoM")
        if data.waist is not None:
            ax.plot(t, data.waist[:, i], color=COLORS["base"], lw=1.4, label="planned base")
        ax.plot(t, sim.base_position[:, i], color=COLORS["base"], lw=1.2, ls="--", label="simulated base")
        if np.isfinite(sim.fell_at):
            ax.axvline(sim.fell_at, color=COLORS["fall"], lw=1.2, ls=":", label="fall detected")
        ax.set_ylabel(f"{axis} [m]")
        ax.set_title(f"along {axis}")
    legend(ax_x, loc="upper left", ncols=2)
    ax_y.set_xlabel("time [s]")
    if sim.cop is None:
        notes.append("no /simulation/cop")
    draw_top_view(fig, data, ax=ax_top, numbers=False)
    if sim.cop is not None:
        ax_top.plot(sim.cop[:, 0], sim.cop[:, 1], color=COLORS["cop"], lw=0.7, alpha=0.85, label="simulated CoP")
    ax_top.plot(sim.base_position[:, 0], sim.base_position[:, 1], color=COLORS["base"], lw=1.2, ls="--",
                label="simulated base")
    if data.waist is not None:
        ax_top.plot(data.waist[:, 0], data.waist[:, 1], color=COLORS["base"], lw=1.2, label="planned base")
    ax_top.set_title("top view")
    legend(ax_top, loc="best", fontsize="x-small")
    verdict = sim.verdict + (f" at t = {sim.fell_at:.2f} s" if np.isfinite(sim.fell_at) else "")
    suptitle(fig, data, f"pybullet replay ({verdict}) against the plan")
    return notes
