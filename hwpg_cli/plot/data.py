"""Everything ``hwpg plot`` draws, read once from a trajectory file into arrays.

Optional datasets come back as ``None``; the figures draw what exists and the
command says what it left out. A file that is unreadable, or whose datasets
disagree with the layout (``docs/hdf5.md``), is refused with a one-line
:class:`~hwpg_cli.errors.TrajectoryFileError` (exit 2).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hwpg_cli.errors import RobotFileError, TrajectoryFileError
from hwpg_cli.io.reading import load_trajectory, obstacle_corners, optional, read, text

SIDES = ("left", "right")


@dataclass(frozen=True, eq=False)
class Footsteps:
    """``/footsteps``: M placements (positions [m], yaw [rad], side ±1, times [s]) and the sole rectangle."""

    position: np.ndarray
    yaw: np.ndarray
    side: np.ndarray
    t_land: np.ndarray
    t_liftoff: np.ndarray
    sole: tuple[float, float, float, float] | None  # xmin, xmax, ymin, ymax [m]


@dataclass(frozen=True, eq=False)
class Joints:
    """The leg joints of ``/joints/q`` and their limits (rad)."""

    legs: dict[str, list[str]]  # side → joint names, hip to ankle
    q: dict[str, np.ndarray]  # joint name → (N,) [rad]
    lower: dict[str, float]
    upper: dict[str, float]
    labels: dict[str, str] = field(default_factory=dict)  # joint name → "hip yaw", "knee", … (by the model)


@dataclass(frozen=True, eq=False)
class Simulation:
    """The parts of ``/simulation`` that are drawn."""

    base_position: np.ndarray  # (N, 3)
    com: np.ndarray | None
    cop: np.ndarray | None  # (N, 2)
    verdict: str
    fell_at: float
    contact_force: dict[str, np.ndarray] | None = None  # side → (N, 3) [N], force of the ground on the foot
    tilt: np.ndarray | None = None  # (N,) [rad] measured against planned base z axis
    fall_tilt: float = float("nan")  # [rad] the tilt the replay calls a fall
    weight: float = float("nan")  # [N] mass · gravity


@dataclass(eq=False)
class PlotData:
    """A trajectory file's contents for drawing (see ``docs/hdf5.md`` for meanings)."""

    path: Path
    script_name: str
    robot: str
    algorithm: str
    stages: int
    multibody: bool
    time: np.ndarray
    com: np.ndarray
    zmp_ref: np.ndarray
    feet: dict[str, np.ndarray]  # side → (N, 3)
    contact: dict[str, np.ndarray] | None  # side → (N,) bool
    pitch: dict[str, np.ndarray] | None
    footsteps: Footsteps
    zmp_mb: np.ndarray | None = None
    zmp_mb_stage1: np.ndarray | None = None
    waist: np.ndarray | None = None  # (N, 3) from /joints/q
    joints: Joints | None = None
    simulation: Simulation | None = None
    #: (K, 8, 3) corners of the obstacles of a step-over plan (``/obstacles/corners``) [m]
    obstacles: np.ndarray | None = None
    #: the distinct support polygons of a PBW plan (``/pbw/polygons``), each (v, 2) [m]
    pbw_polygons: list[np.ndarray] | None = None
    notes: list[str] = field(default_factory=list)  # what could not be read (non-fatal)

    @property
    def n(self) -> int:
        return int(self.time.shape[0])

    def label(self) -> str:
        """``script — robot`` for titles."""
        return f"{self.script_name} — {self.robot}"


def load_plot_data(path: str | Path) -> PlotData:
    """Read a trajectory file for plotting.

    Raises:
        TrajectoryFileError: (exit 2) not an hwpg trajectory, newer format, truncated,
            corrupt, or datasets with the wrong shapes.
    """
    return load_trajectory(path, _load)


def _load(f, path: Path) -> PlotData:
    time = read(f, "time", None)
    if time.ndim != 1 or time.shape[0] < 1:
        raise TrajectoryFileError("/time is not a non-empty vector")
    n = time.shape[0]
    feet, contact, pitch = _feet(f, n)
    footsteps = _footsteps(f)  # read before the rest, as the first error a file has is the one said
    data = PlotData(
        path=path,
        script_name=text(f.attrs.get("script_name", path.name)),
        robot=text(f.attrs.get("robot", "?")),
        algorithm=text(f.attrs.get("zmp_algorithm", "")),
        stages=int(f.attrs.get("stages", 1)),
        multibody=bool(f.attrs.get("multibody", False)),
        time=time,
        com=read(f, "com/position", n, 3),
        zmp_ref=read(f, "zmp/reference", n, 2),
        feet=feet,
        contact=contact,
        pitch=pitch,
        footsteps=footsteps,
        zmp_mb=optional(f, "zmp/multibody", n, 2),
        zmp_mb_stage1=optional(f, "zmp/multibody_stage1", n, 2),
    )
    if "joints/q" in f:
        q = read(f, "joints/q", n)
        if q.ndim != 2 or q.shape[1] < 7:
            raise TrajectoryFileError(f"/joints/q has shape {q.shape}, expected (N, 7 + joints)")
        data.waist = q[:, :3]
        data.joints = _leg_joints(f, q, data)
    if "simulation" in f:
        data.simulation = _simulation(f["simulation"], n, data)
    data.obstacles = obstacle_corners(f)
    data.pbw_polygons = _pbw_polygons(f)
    return data


def _feet(f, n: int) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray] | None, dict[str, np.ndarray] | None]:
    """The feet's (n, 3) positions [m], and their contact flags and pitch [rad] when the file has them."""
    feet = {s: read(f, f"feet/{s}/position", n, 3) for s in SIDES}
    contact = None
    if all(f"feet/{s}/contact" in f for s in SIDES):
        contact = {s: read(f, f"feet/{s}/contact", n, dtype=bool) for s in SIDES}
    pitch = None
    if all(f"feet/{s}/pitch" in f for s in SIDES):
        pitch = {s: read(f, f"feet/{s}/pitch", n) for s in SIDES}
    return feet, contact, pitch


def _footsteps(f) -> Footsteps:
    """/footsteps, with the sole rectangle of its attributes when they are all there."""
    fs_pos = read(f, "footsteps/position", None, 3)
    m = fs_pos.shape[0]
    g = f["footsteps"]
    sole = None
    if all(k in g.attrs for k in ("sole_xmin", "sole_xmax", "sole_ymin", "sole_ymax")):
        xmin, xmax, ymin, ymax = (float(g.attrs[k]) for k in ("sole_xmin", "sole_xmax", "sole_ymin", "sole_ymax"))
        sole = (xmin, xmax, ymin, ymax)
    return Footsteps(
        position=fs_pos,
        yaw=read(f, "footsteps/yaw", m) if "footsteps/yaw" in f else np.zeros(m),
        side=read(f, "footsteps/side", m, dtype=int) if "footsteps/side" in f else np.zeros(m, int),
        t_land=read(f, "footsteps/t_land", m) if "footsteps/t_land" in f else np.full(m, np.nan),
        t_liftoff=read(f, "footsteps/t_liftoff", m) if "footsteps/t_liftoff" in f else np.full(m, np.nan),
        sole=sole,
    )


def _pbw_polygons(f) -> list[np.ndarray] | None:
    """The PBW QP's constraint polygons [m] (those of at least three vertices), or None."""
    if "pbw/polygons" not in f or "pbw/vertex_count" not in f:
        return None
    polys = read(f, "pbw/polygons", None)
    count = read(f, "pbw/vertex_count", polys.shape[0], dtype=int)
    if polys.ndim != 3 or polys.shape[2] != 2 or (count < 0).any() or (count > polys.shape[1]).any():
        raise TrajectoryFileError(f"/pbw/polygons {polys.shape} and /pbw/vertex_count do not match")
    return [polys[i, :c] for i, c in enumerate(count) if c >= 3]


def _leg_joints(f, q: np.ndarray, data: PlotData) -> Joints | None:
    g = f["joints"]
    names = [text(x) for x in g.attrs.get("joint_names", [])]
    if names and names[0] == "root_joint":
        names = names[1:]
    if len(names) != q.shape[1] - 7:
        data.notes.append(f"leg_joints: /joints has {len(names)} joint names for {q.shape[1] - 7} coordinates")
        return None
    legs = None
    if "legs" in g.attrs:
        try:
            legs = json.loads(text(g.attrs["legs"]))
        except ValueError:
            legs = None
    if legs is None and "robot_file" in f.attrs:
        from hwpg_cli.robot.robot_file import parse_robot_spec

        try:
            spec = parse_robot_spec(text(f.attrs["robot_file"]), "robot_file")
            legs = {s: list(spec.legs[s].joints) for s in SIDES}
        except (RobotFileError, KeyError):
            legs = None
    if not isinstance(legs, dict) or not all(isinstance(legs.get(s), list) for s in SIDES):
        data.notes.append("leg_joints: the file does not say which joints are the legs")
        return None
    column = {name: 7 + i for i, name in enumerate(names)}
    missing = [j for s in SIDES for j in legs[s] if j not in column]
    if missing:
        data.notes.append(f"leg_joints: leg joint(s) {', '.join(missing)} not in /joints")
        return None
    nj = len(names)
    lower = read(f, "joints/limits/lower", nj) if "joints/limits/lower" in f else np.full(nj, np.nan)
    upper = read(f, "joints/limits/upper", nj) if "joints/limits/upper" in f else np.full(nj, np.nan)
    labels: dict[str, str] = {}
    if "robot_file" in f.attrs:
        from hwpg_cli.plot.joint_names import leg_joint_labels
        from hwpg_cli.robot.robot_file import parse_robot_spec

        try:
            labels = leg_joint_labels(parse_robot_spec(text(f.attrs["robot_file"]), "robot_file").urdf,
                                      {s: list(legs[s]) for s in SIDES})
        except (RobotFileError, ValueError, RuntimeError, LookupError) as exc:
            data.notes.append(f"leg_joints: joints named as in the model ({str(exc).splitlines()[0][:80]})")
    return Joints(
        labels=labels,
        legs={s: list(legs[s]) for s in SIDES},
        q={j: q[:, column[j]] for s in SIDES for j in legs[s]},
        lower={j: float(lower[column[j] - 7]) for s in SIDES for j in legs[s]},
        upper={j: float(upper[column[j] - 7]) for s in SIDES for j in legs[s]},
    )


def _simulation(g, n: int, data: PlotData) -> Simulation | None:
    if "base_position" not in g:
        data.notes.append("simulation: /simulation has no base_position")
        return None
    base = np.asarray(g["base_position"][()], float)
    if base.shape != (n, 3):
        data.notes.append(f"simulation: /simulation/base_position has shape {base.shape}, expected ({n}, 3)")
        return None

    def opt(name, width):
        if name not in g:
            return None
        a = np.asarray(g[name][()], float)
        return a if a.shape == (n, width) else None

    forces = {s: opt(f"contact_force_{s}", 3) for s in SIDES}
    both = {s: v for s, v in forces.items() if v is not None}  # both feet's forces, or none
    tilt = np.asarray(g["tilt"][()], float) if "tilt" in g and g["tilt"].shape == (n,) else None
    return Simulation(base_position=base, com=opt("com", 3), cop=opt("cop", 2),
                      verdict=text(g.attrs.get("verdict", "?")),
                      fell_at=float(g.attrs.get("fell_at", np.nan)),
                      contact_force=both if len(both) == len(forces) else None,
                      tilt=tilt, fall_tilt=float(g.attrs.get("fall_tilt", np.nan)),
                      weight=float(g.attrs.get("mass", np.nan)) * float(g.attrs.get("gravity", np.nan)))
