"""Figure 5: the leg joint trajectories against their limits."""

from __future__ import annotations

import numpy as np

from hwpg_cli.plot.style import COLORS, legend, shade_support, support_phases, suptitle


def _short(name: str, side: str) -> str:
    for token in (f"_{side}_", f"{side}_", f"_{side}"):
        if token in name:
            return name.replace(token, "_*_" if token == f"_{side}_" else "*_", 1)
    return name


def draw_leg_joints(fig, data) -> list[str]:
    """One panel per leg joint (hip to ankle), both legs, their limits dashed."""
    j = data.joints
    n = max(len(j.legs["left"]), len(j.legs["right"]))
    cols = 2 if n > 1 else 1
    rows = int(np.ceil(n / cols))
    axes = fig.subplots(rows, cols, sharex=True, squeeze=False)
    phases = support_phases(data)
    t = data.time
    notes = []
    for k in range(rows * cols):
        ax = axes[k // cols][k % cols]
        if k >= n:
            ax.set_visible(False)
            continue
        shade_support(ax, phases)
        titles = []
        for side in ("left", "right"):
            if k >= len(j.legs[side]):
                continue
            name = j.legs[side][k]
            titles.append(name)
            ax.plot(t, np.degrees(j.q[name]), color=COLORS[side], lw=1.4, label=f"{side}")
            for bound, which in ((j.lower[name], "lower"), (j.upper[name], "upper")):
                if np.isfinite(bound):
                    ax.axhline(np.degrees(bound), color=COLORS[side], ls="--", lw=1.0, alpha=0.8,
                               label=f"{side} limits" if which == "lower" else None)
        if titles and all(not (np.isfinite(j.lower[x]) or np.isfinite(j.upper[x])) for x in titles):
            notes.append(f"no limits for {', '.join(titles)}")
        function = j.labels.get(titles[0], "") if titles else ""
        ax.set_title(f"{function} ({' / '.join(titles)})" if function else " / ".join(titles), fontsize="small")
        ax.set_ylabel(f"{function or 'joint'} angle [deg]")
        if k == 0:
            legend(ax, loc="best", ncols=2)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    suptitle(fig, data, "leg joints against their limits (dashed)")
    return notes
