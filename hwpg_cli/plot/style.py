"""Shared look of hwpg's figures: colours, support-phase shading, titles, sizes."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.typing import RcKeyType

#: size of every figure [in]; at the default 100 dpi a PNG is 1200 × 750 px
FIGSIZE = (12.0, 7.5)
DEFAULT_DPI = 100

COLORS = {
    "com": "tab:blue",
    "zmp_ref": "tab:orange",
    "zmp_mb": "tab:green",
    "zmp_mb1": "tab:olive",
    "left": "tab:purple",
    "right": "tab:red",
    "base": "tab:cyan",
    "cop": "tab:brown",
    "fall": "black",
}
#: shading of the support phases
PHASE_STYLE = {
    # strong enough to see on screen and on paper, light enough for the curves over them
    "double": ("0.45", 0.30, "double support"),
    "left": (COLORS["left"], 0.20, "left support"),
    "right": (COLORS["right"], 0.20, "right support"),
}

RC: dict[RcKeyType, Any] = {
    "pdf.fonttype": 42,  # embed TrueType fonts, not Type 3 (journals ask for it)
    "ps.fonttype": 42,
    "svg.fonttype": "path",
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.fontsize": "small",
    "legend.framealpha": 0.85,
    "axes.titlesize": "medium",
    "figure.titlesize": "large",
}


def support_phases(data) -> list[tuple[float, float, str]]:
    """Intervals ``(t0, t1, kind)`` with kind ``double``, ``left``, ``right`` (or ``none``).

    From ``/feet/*/contact`` when present, else from the footsteps' land and
    lift-off times.
    """
    t = data.time
    if data.contact is not None:
        left, right = data.contact["left"], data.contact["right"]
    else:
        fs = data.footsteps
        left, right = np.zeros(t.shape, bool), np.zeros(t.shape, bool)
        for side, a, b in zip(fs.side, fs.t_land, fs.t_liftoff):
            if np.isfinite(a) and np.isfinite(b):
                on = (t >= a - 1e-9) & (t <= b + 1e-9)
                if side > 0:
                    left |= on
                elif side < 0:
                    right |= on
    kind = np.where(left & right, 2, np.where(left, 1, np.where(right, -1, 0)))
    names = {2: "double", 1: "left", -1: "right", 0: "none"}
    out = []
    start = 0
    half = 0.5 * (t[1] - t[0]) if t.shape[0] > 1 else 0.0
    for k in range(1, t.shape[0] + 1):
        if k == t.shape[0] or kind[k] != kind[start]:
            out.append((float(t[start] - half), float(t[k - 1] + half), names[int(kind[start])]))
            start = k
    return out


def shade_support(ax, phases, labelled: set | None = None) -> None:
    """Shade the support phases behind the curves of ``ax``; label each kind once per axes."""
    seen = set() if labelled is None else labelled
    for t0, t1, kind in phases:
        if kind not in PHASE_STYLE:
            continue
        color, alpha, label = PHASE_STYLE[kind]
        ax.axvspan(t0, t1, color=color, alpha=alpha, lw=0, label=label if kind not in seen else None, zorder=0)
        seen.add(kind)


def suptitle(fig, data, what: str) -> None:
    algo = f", {data.algorithm}" if data.algorithm else ""
    stages = f", {data.stages} stage{'s' if data.stages != 1 else ''}" if data.multibody else ""
    fig.suptitle(f"{data.label()}: {what}\n{data.path.name}{algo}{stages}", fontsize="large")


def legend(ax, **kw) -> None:
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc=kw.pop("loc", "best"), **kw)


def rms(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x ** 2))) if x.size else float("nan")
