"""From a trajectory file's data to the HTML page of ``hwpg view``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hwpg_cli.errors import RobotFileError
from hwpg_cli.view import scene
from hwpg_cli.view.data import ViewData
from hwpg_cli.view.meshes import RobotVisual, load_robot_visual
from hwpg_cli.view.page import PageInfo, build_page
from hwpg_cli.view.support import support_phases

#: mesh detail → vertex-clustering cell [m] (0: the URDF's meshes unchanged)
DETAIL_CELL = {"full": 0.0, "medium": 0.004, "low": 0.01}


@dataclass(frozen=True)
class ViewOptions:
    """How the page is made: frame rate [1/s], frame budget, mesh detail, simulated robot ghost."""

    fps: float = 30.0
    max_frames: int = 6000
    detail: str = "full"


@dataclass(frozen=True)
class ViewPage:
    """The page and what went into it (for the command's summary line)."""

    html: str
    frames: int
    fps: float
    triangles: int
    notes: tuple[str, ...]


def _urdf(data: ViewData) -> str | None:
    from hwpg_cli.robot.robot_file import parse_robot_spec

    if not data.robot_file:
        return None
    spec = parse_robot_spec(data.robot_file, f"{data.path}:/robot_file")
    return spec.urdf if spec.multibody else None


def _legend(data: ViewData) -> list[tuple[str, int]]:
    c = scene.COLORS
    items = [("left foot", c["left"]), ("right foot", c["right"]), ("CoM", c["com"]),
             ("ZMP reference", c["zmp_reference"]), ("support polygon", 0xFFD700)]
    if data.com_mb is not None:
        items.append(("multibody CoM", c["com_multibody"]))
    if data.zmp_mb is not None:
        items.append(("multibody ZMP", c["zmp_multibody"]))
    if data.simulation is not None:
        items.append((f"simulated base ({data.simulation.verdict})", c["simulation"]))
    if data.obstacles is not None:
        items.append(("obstacle", c["obstacle"]))
    return items


def build_view(data: ViewData, options: ViewOptions = ViewOptions()) -> ViewPage:
    """The page of a plan.

    Raises:
        RobotFileError: (exit 2) the file's robot has no loadable visual model.
        ViewerMissing: (exit 1) meshcat is not installed.
    """
    frames = scene.choose_frames(data.time, options.fps, options.max_frames)
    notes: list[str] = []
    if frames.fps < options.fps:
        notes.append(f"{frames.index.size} frames at {frames.fps:.3g} fps (--max-frames {options.max_frames})")
    urdf = _urdf(data)
    visual: RobotVisual | None = None
    if urdf is not None and data.q is not None:
        visual = load_robot_visual(urdf, data.q[frames.index], DETAIL_CELL[options.detail])
        objects, clips = scene.robot(visual, frames)
    else:
        if urdf is not None:
            raise RobotFileError(f"{data.path}: a multibody plan without /joints/q")
        objects, clips = scene.point_mass_robot(data, frames)
    marker_objects, marker_clips = scene.markers(data, frames)
    commands = [scene.ground(data), *scene.footprints(data), *scene.obstacles(data), *scene.traces(data),
                *objects, *marker_objects, scene.animation(clips + marker_clips)]
    focus = data.q[frames.index, :2] if data.q is not None else data.com[frames.index, :2]
    info = PageInfo(
        title=f"{data.script_name} — {data.robot}",
        t0=float(data.time[0]),
        dt=float(np.median(np.diff(data.time))) if data.n > 1 else 0.005,
        fps=frames.fps,
        focus=focus,
        focus_height=float(np.median(data.com[:, 2])) * 0.8,
        support=support_phases(data),
        legend=_legend(data),
    )
    return ViewPage(build_page(commands, info), int(frames.index.size), frames.fps,
                    visual.triangles if visual is not None else 0, tuple(notes))
