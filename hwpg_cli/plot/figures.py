"""The registry of ``hwpg plot``'s figures, and rendering them to bytes.

Every figure is rendered in memory first; files are written only when all of
them succeeded (so a failure leaves nothing behind).
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass

from hwpg_cli.plot.data import PlotData
from hwpg_cli.plot.joints import draw_leg_joints
from hwpg_cli.plot.simulation import draw_simulation
from hwpg_cli.plot.style import DEFAULT_DPI, FIGSIZE, RC
from hwpg_cli.plot.timeseries import draw_com_zmp_xy, draw_feet, draw_zmp_error
from hwpg_cli.plot.topview import draw_top_view
from hwpg_cli.plot.validation import draw_validation
from hwpg_cli.plot.validation import unavailable as _needs_validation

FORMATS = ("png", "pdf", "svg")


@dataclass(frozen=True)
class FigureSpec:
    """One figure: its file name, what it shows, how to draw it and when it cannot be drawn."""

    name: str
    description: str
    draw: Callable[[object, PlotData], list[str]]
    unavailable: Callable[[PlotData], str]  # reason it cannot be drawn, or ""


def _needs_multibody_zmp(d: PlotData) -> str:
    if d.zmp_mb is not None:
        return ""
    return "point-mass plan: no multibody ZMP" if not d.multibody else "no /zmp/multibody"


def _needs_joints(d: PlotData) -> str:
    if d.joints is not None:
        return ""
    if d.waist is None:
        return "point-mass plan: no /joints"
    return next((n.split(": ", 1)[1] for n in d.notes if n.startswith("leg_joints:")), "no leg joints")


def _needs_simulation(d: PlotData) -> str:
    if d.simulation is not None:
        return ""
    return next((n.split(": ", 1)[1] for n in d.notes if n.startswith("simulation:")),
                "no /simulation group (run 'hwpg simulate' first)")


FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("com_zmp_xy", "x(t), y(t): CoM, ZMP reference, multibody ZMP, feet; support phases shaded",
               draw_com_zmp_xy, lambda d: ""),
    FigureSpec("top_view", "top view: numbered footprints, double-support polygons, ZMP and CoM paths",
               draw_top_view, lambda d: ""),
    FigureSpec("feet", "foot heights z(t), and pitch when :omega is not 0", draw_feet, lambda d: ""),
    FigureSpec("zmp_error", "|ZMP_mb - ZMP_ref| before and after the second stage (max, RMS)",
               draw_zmp_error, _needs_multibody_zmp),
    FigureSpec("leg_joints", "leg joint trajectories against their limits", draw_leg_joints, _needs_joints),
    FigureSpec("validation", "what the checks measure: ZMP margin to the support polygon, joint velocities against "
               "their limits; failing samples in red", draw_validation, _needs_validation),
    FigureSpec("simulation", "pybullet replay: simulated base and CoP against the planned CoM and ZMP",
               draw_simulation, _needs_simulation),
)
FIGURE_NAMES = tuple(f.name for f in FIGURES)


@dataclass(frozen=True)
class Rendered:
    name: str
    content: bytes
    notes: list[str]


def new_figure(interactive: bool, dpi: int):
    """A figure of the standard size: a pyplot one for ``--show``, a bare (headless) one otherwise."""
    if interactive:
        import matplotlib.pyplot as plt

        return plt.figure(figsize=FIGSIZE, dpi=dpi, layout="constrained")
    from matplotlib.figure import Figure

    return Figure(figsize=FIGSIZE, dpi=dpi, layout="constrained")


def render(data: PlotData, specs, fmt: str = "png", dpi: int = DEFAULT_DPI, interactive: bool = False
           ) -> tuple[list[Rendered], list[tuple[str, str]], list]:
    """Draw ``specs`` that ``data`` allows.

    Returns:
        (rendered figures, skipped ``(name, reason)``, the matplotlib figures when
        ``interactive`` — kept open for ``plt.show()``).
    """
    import matplotlib

    rendered, skipped, open_figs = [], [], []
    with matplotlib.rc_context(RC):
        for spec in specs:
            reason = spec.unavailable(data)
            if reason:
                skipped.append((spec.name, reason))
                continue
            fig = new_figure(interactive, dpi)
            notes = spec.draw(fig, data)
            buf = io.BytesIO()
            fig.savefig(buf, format=fmt, dpi=dpi, metadata=_metadata(fmt, data))
            rendered.append(Rendered(spec.name, buf.getvalue(), notes))
            if interactive:
                open_figs.append(fig)
    return rendered, skipped, open_figs


def _metadata(fmt: str, data: PlotData) -> dict:
    title = f"{data.label()} ({data.path.name})"
    if fmt == "png":
        return {"Title": title, "Software": "hwpg plot"}
    if fmt == "pdf":
        return {"Title": title, "Creator": "hwpg plot", "CreationDate": None}
    return {"Title": title, "Date": None}
