"""What ``hwpg view`` draws, read once from a trajectory file (``docs/hdf5.md``).

Optional groups come back as ``None``. A file whose datasets disagree with the
layout is refused with a one-line :class:`~hwpg_cli.errors.TrajectoryFileError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hwpg_cli.errors import TrajectoryFileError
from hwpg_cli.geometry.rotations import yaw_to_quat
from hwpg_cli.io.reading import load_trajectory, obstacle_corners, optional, read, text

SIDES = ("left", "right")


@dataclass(frozen=True, eq=False)
class SimulationTrace:
    """The measured motion of ``/simulation`` (NaN rows after a fall)."""

    base_position: np.ndarray  # (N, 3) [m]
    base_orientation: np.ndarray | None  # (N, 4) x y z w
    com: np.ndarray | None  # (N, 3) [m]
    joint_positions: np.ndarray | None  # (N, nq - 7) [rad]
    simulated: np.ndarray  # (N,) bool
    verdict: str


@dataclass(frozen=True, eq=False)
class ViewData:
    """A trajectory file's contents for the 3D view. Positions [m], angles [rad], times [s]."""

    path: Path
    script_name: str
    robot: str
    robot_file: str  # TOML text of the robot file used
    time: np.ndarray  # (N,)
    com: np.ndarray  # (N, 3)
    zmp_ref: np.ndarray  # (N, 2)
    feet: dict[str, np.ndarray]  # side -> (N, 3)
    feet_orientation: dict[str, np.ndarray]  # side -> (N, 4) x y z w
    contact: dict[str, np.ndarray]  # side -> (N,) bool
    footsteps: np.ndarray  # (M, 5): x, y, z, yaw, side
    sole: tuple[float, float, float, float]  # xmin, xmax, ymin, ymax in the sole frame
    q: np.ndarray | None = None  # (N, nq) pinocchio order
    com_mb: np.ndarray | None = None  # (N, 3)
    zmp_mb: np.ndarray | None = None  # (N, 2)
    obstacles: np.ndarray | None = None  # (K, 8, 3) corners
    simulation: SimulationTrace | None = None

    @property
    def n(self) -> int:
        return int(self.time.shape[0])


def load_view_data(path: str | Path) -> ViewData:
    """Read a trajectory file for the 3D view.

    Raises:
        TrajectoryFileError: (exit 2) not an hwpg trajectory, newer format, truncated,
            corrupt, or datasets with the wrong shapes.
    """
    return load_trajectory(path, _load)


def _footsteps(f: Any) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    pos = read(f, "footsteps/position", None, 3)
    m = pos.shape[0]
    yaw = read(f, "footsteps/yaw", m) if "footsteps/yaw" in f else np.zeros(m)
    side = read(f, "footsteps/side", m) if "footsteps/side" in f else np.zeros(m)
    keys = ("sole_xmin", "sole_xmax", "sole_ymin", "sole_ymax")
    attrs = f["footsteps"].attrs
    sole = tuple(float(attrs[k]) for k in keys) if all(k in attrs for k in keys) else (-0.1, 0.1, -0.06, 0.06)
    return np.column_stack([pos, yaw, side]), (sole[0], sole[1], sole[2], sole[3])


def _load(f: Any, path: Path) -> ViewData:
    time = read(f, "time", None)
    if time.ndim != 1 or time.shape[0] < 1:
        raise TrajectoryFileError("/time is not a non-empty vector")
    n = time.shape[0]
    footsteps, sole = _footsteps(f)
    q = None
    if "joints/q" in f:
        q = read(f, "joints/q", n)
        if q.ndim != 2 or q.shape[1] < 7:
            raise TrajectoryFileError(f"/joints/q has shape {q.shape}, expected (N, 7 + joints)")
    return ViewData(
        path=path,
        script_name=text(f.attrs.get("script_name", path.name)),
        robot=text(f.attrs.get("robot", "?")),
        robot_file=text(f.attrs.get("robot_file", "")),
        time=time,
        com=read(f, "com/position", n, 3),
        zmp_ref=read(f, "zmp/reference", n, 2),
        feet={s: read(f, f"feet/{s}/position", n, 3) for s in SIDES},
        feet_orientation={s: _orientation(f, s, n) for s in SIDES},
        contact={s: read(f, f"feet/{s}/contact", n, dtype=bool) if f"feet/{s}/contact" in f
                 else np.ones(n, bool) for s in SIDES},
        footsteps=footsteps,
        sole=sole,
        q=q,
        com_mb=optional(f, "com/multibody", n, 3),
        zmp_mb=optional(f, "zmp/multibody", n, 2),
        obstacles=obstacle_corners(f),
        simulation=_simulation(f, n),
    )


def _orientation(f: Any, side: str, n: int) -> np.ndarray:
    name = f"feet/{side}/orientation"
    if name in f:
        return read(f, name, n, 4)
    yaw = read(f, f"feet/{side}/yaw", n) if f"feet/{side}/yaw" in f else np.zeros(n)
    return yaw_to_quat(yaw)


def _simulation(f: Any, n: int) -> SimulationTrace | None:
    if "simulation/base_position" not in f:
        return None
    g = "simulation/"
    simulated = (read(f, g + "simulated", n, dtype=bool) if g + "simulated" in f
                 else np.ones(n, bool))
    joints = optional(f, g + "joint_positions", n)
    return SimulationTrace(
        base_position=read(f, g + "base_position", n, 3),
        base_orientation=optional(f, g + "base_orientation", n, 4),
        com=optional(f, g + "com", n, 3),
        joint_positions=joints if joints is not None and joints.ndim == 2 else None,
        simulated=simulated,
        verdict=text(f["simulation"].attrs.get("verdict", "?")),
    )
