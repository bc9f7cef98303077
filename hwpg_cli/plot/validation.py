"""The ``validation`` figure: what the checks measure, over time, failing samples marked.

Top: the ZMP's distance to the edge of the support polygon (``/validation/zmp_support``,
> 0 inside) against the check's threshold. Bottom: each joint's ``|v| / limit``
(``/joints/v``, ``/joints/limits/velocity``) for the joints that come closest to a
limit, against 100 %. Samples that fail a check are marked in red, so a failed
plan shows where and why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hwpg_cli.io.reading import text
from hwpg_cli.plot.style import legend, shade_support, support_phases, suptitle

#: joints drawn in the velocity panel (the closest to a limit)
SHOWN_JOINTS = 6
FAIL_COLOR = "#d62728"


@dataclass(frozen=True, eq=False)
class ValidationSeries:
    """What the figure draws, read from the file (None: the file does not have it).

    Attributes:
        zmp_margin: (N,) [m] signed distance of the checked ZMP to the polygon edge.
        zmp_threshold: smallest allowed margin [m]; zmp_source: which ZMP was checked.
        ratio: (N, J) |v| / velocity limit of the joints with a limit; names: their names.
    """

    zmp_margin: np.ndarray | None
    zmp_threshold: float
    zmp_source: str
    ratio: np.ndarray | None
    names: tuple[str, ...]


def read_series(path) -> ValidationSeries:
    """Read the margins of ``path`` (an hwpg trajectory file)."""
    import h5py

    with h5py.File(path, "r") as f:
        margin, thr, source = None, 0.0, ""
        if "validation/zmp_support" in f:
            ds = f["validation/zmp_support"]
            margin, thr = np.asarray(ds[()], dtype=float), float(ds.attrs.get("threshold", 0.0))
            source = text(f["validation"].attrs.get("zmp_source", ""))
        ratio, names = None, tuple[str, ...]()
        if "joints/v" in f and "joints/limits/velocity" in f:
            v = np.abs(np.asarray(f["joints/v"][()], dtype=float)[:, 6:])
            vmax = np.asarray(f["joints/limits/velocity"][()], dtype=float)
            all_names = [text(n) for n in f["joints"].attrs.get("joint_names", [])][1:]
            bounded = np.isfinite(vmax) & (vmax > 0) & (vmax < 1e6)
            if bounded.any() and v.shape[1] == vmax.shape[0]:
                ratio = v[:, bounded] / vmax[bounded]
                names = tuple(n for n, b in zip(all_names or [f"joint {i}" for i in range(v.shape[1])], bounded)
                              if b)
    return ValidationSeries(margin, thr, source, ratio, names)


def unavailable(data) -> str:
    """Why the figure cannot be drawn for ``data`` ('' if it can)."""
    s = read_series(data.path)
    if s.zmp_margin is None and s.ratio is None:
        return "no /validation/zmp_support (run 'hwpg validate') and no joint velocities"
    return ""


def _mark(ax, t: np.ndarray, y: np.ndarray, bad: np.ndarray, label: str) -> None:
    if bad.any():
        ax.plot(t[bad], y[bad], ls="none", marker="o", ms=4, color=FAIL_COLOR, label=label, zorder=5)


def _zmp_panel(ax, t: np.ndarray, s: ValidationSeries) -> str:
    assert s.zmp_margin is not None
    m = np.asarray(s.zmp_margin) * 1e3
    ax.plot(t, m, lw=1.3, color="k", label=f"margin of /{s.zmp_source or 'zmp'}")
    ax.axhline(s.zmp_threshold * 1e3, color=FAIL_COLOR, ls="--", lw=1.0, label="threshold")
    bad = np.asarray(np.isfinite(m) & (m < s.zmp_threshold * 1e3))
    _mark(ax, t, m, bad, f"failing ({int(bad.sum())} samples)")
    ax.set_ylabel("ZMP margin to the\nsupport polygon [mm]")
    legend(ax, loc="lower right", ncols=3)
    return f"zmp_support: {int(bad.sum())} failing samples" if bad.any() else ""


def _velocity_panel(ax, t: np.ndarray, s: ValidationSeries) -> str:
    assert s.ratio is not None
    r = np.asarray(s.ratio)
    order = np.argsort(-r.max(axis=0))[:SHOWN_JOINTS]
    for j in order:
        ax.plot(t, 100 * r[:, j], lw=1.1, label=f"{s.names[j]} (max {100 * r[:, j].max():.0f} %)")
    ax.axhline(100.0, color=FAIL_COLOR, ls="--", lw=1.0, label="limit")
    bad = np.asarray(r > 1.0)
    worst = r.max(axis=1)
    over = np.asarray(bad.any(axis=1))
    _mark(ax, t, 100 * worst, over, f"over a limit ({int(over.sum())} samples)")
    ax.set_ylabel("|joint velocity| /\nits limit [%]")
    ax.set_ylim(bottom=0.0)
    legend(ax, loc="upper right", ncols=2)
    names = sorted({s.names[j] for j in np.flatnonzero(bad.any(axis=0))})
    return f"joint_velocities: over a limit: {', '.join(names)}" if names else ""


def draw_validation(fig, data) -> list[str]:
    """Two panels sharing the time axis: ZMP margin, joint velocities against their limits."""
    s = read_series(data.path)
    if data.n != next((a.shape[0] for a in (s.zmp_margin, s.ratio) if a is not None), data.n):
        from dataclasses import replace

        from hwpg_cli.plot.window import window_rows  # hwpg plot --from/--to: the same rows as data.time

        rows = window_rows(data.path, data.time)
        s = replace(s, zmp_margin=None if s.zmp_margin is None else s.zmp_margin[rows],
                    ratio=None if s.ratio is None else s.ratio[rows])
    panels = [p for p, ok in ((_zmp_panel, s.zmp_margin is not None), (_velocity_panel, s.ratio is not None)) if ok]
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    phases = support_phases(data)
    t = data.time
    notes: list[str] = []
    labelled: set = set()  # the support phases in the first panel's legend only
    for ax, panel in zip(axes, panels):
        shade_support(ax, phases, labelled)
        note = panel(ax, t, s)
        if note:
            notes.append(note)
    axes[-1].set_xlabel("time [s]")
    if s.zmp_margin is None:
        notes.append("no /validation/zmp_support: run 'hwpg validate' for the ZMP margin")
    suptitle(fig, data, "validation: ZMP margin and joint velocities, failing samples in red")
    return notes
