"""What ``hwpg simulate`` reads from a trajectory file, checked, as plain arrays."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hwpg_cli.errors import BadInput, HwpgError, TrajectoryFileError
from hwpg_cli.io.trajectory_file import open_trajectory
from hwpg_cli.robot.robot_file import RobotSpec, parse_robot_spec


@dataclass(frozen=True, eq=False)
class PlanToReplay:
    """A whole-body plan, ready to replay.

    Attributes:
        path: the trajectory file.
        robot: the robot file stored in the trajectory.
        time: (N,) sample times [s].
        control_period: T [s].
        q: (N, nq) configurations, free flyer x y z qx qy qz qw first.
        v: (N, nv) generalized velocities (free flyer in the waist frame first).
        joint_names: actuated joint names, in the order of ``q[:, 7:]``.
        zmp_reference: (N, 2) planned ZMP [m].
        com: (N, 3) planned CoM [m].
        contact: side → (N,) planned support flags.
        script_name: for titles and messages.
        robot_model: the root attribute ``robot_model`` (model file and package version).
    """

    path: Path
    robot: RobotSpec
    time: np.ndarray
    control_period: float
    q: np.ndarray
    v: np.ndarray
    joint_names: tuple[str, ...]
    zmp_reference: np.ndarray
    com: np.ndarray
    contact: dict[str, np.ndarray]
    script_name: str
    robot_model: str = ""

    @property
    def n(self) -> int:
        return int(self.time.shape[0])


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    return str(value)


def load_plan(path: str | Path) -> PlanToReplay:
    """Read and check a trajectory file for replay.

    Raises:
        TrajectoryFileError: (exit 2) not a readable hwpg trajectory.
        BadInput: (exit 2) a point-mass plan: simulation needs ``/joints``.
    """
    path = Path(path)
    with open_trajectory(path) as f:
        try:
            robot_spec = _whole_body_robot(f, path)
            time = np.asarray(f["time"][:], float)
            fields = {
                "q": np.asarray(f["joints/q"][:], float),
                "v": np.asarray(f["joints/v"][:], float),
                "zmp_reference": np.asarray(f["zmp/reference"][:], float),
                "com": np.asarray(f["com/position"][:], float),
            }
            names = [_text(x) for x in f["joints"].attrs.get("joint_names", [])]
            T = float(f.attrs.get("control_period", time[1] - time[0] if len(time) > 1 else 0.005))
            contact = {side: (np.asarray(f[f"feet/{side}/contact"][:], bool) if f"feet/{side}/contact" in f
                              else _contact_from_footsteps(f, side, time)) for side in ("left", "right")}
            script_name = _text(f.attrs.get("script_name", path.name))
            robot_model = _text(f.attrs.get("robot_model", ""))
        except HwpgError:
            raise
        except (OSError, KeyError, ValueError, TypeError, RuntimeError) as exc:
            first = str(exc).splitlines()[0][:160] if str(exc) else type(exc).__name__
            raise TrajectoryFileError(f"{path}: corrupt HDF5 file ({first})") from exc
    if names and names[0] == "root_joint":
        names = names[1:]
    _check_arrays(path, time, names, **fields)
    return PlanToReplay(path=path, robot=robot_spec, time=time, control_period=T, joint_names=tuple(names),
                        contact=contact, script_name=script_name, robot_model=robot_model, **fields)


def _whole_body_robot(f, path: Path) -> RobotSpec:
    """The robot file stored in the trajectory, which must be a whole-body plan's."""
    if not bool(f.attrs.get("multibody", False)) or "joints/q" not in f:
        robot = _text(f.attrs.get("robot", "?"))
        raise BadInput(f"{path}: simulation needs a whole-body plan, and this is a point-mass plan "
                       f"(robot {robot!r}, no /joints); plan it with a multibody robot (e.g. --robot talos)")
    if "robot_file" not in f.attrs:
        raise TrajectoryFileError(f"{path}: missing root attribute robot_file")
    spec = parse_robot_spec(_text(f.attrs["robot_file"]), f"{path}:robot_file")
    if not spec.multibody:
        raise BadInput(f"{path}: simulation needs a whole-body plan, and the stored robot file is a point mass")
    return spec


def _check_arrays(path: Path, time: np.ndarray, names: list[str], q: np.ndarray, v: np.ndarray,
                  zmp_reference: np.ndarray, com: np.ndarray) -> None:
    """Shapes and values a replay relies on, or a TrajectoryFileError naming the file."""
    n = time.shape[0]
    if n < 2:
        raise TrajectoryFileError(f"{path}: the plan has {n} sample(s); nothing to replay")
    if q.ndim != 2 or q.shape[1] < 8 or v.shape != (n, q.shape[1] - 1):
        raise TrajectoryFileError(f"{path}: /joints/q {q.shape} and /joints/v {v.shape} do not match a "
                                  "free-flyer robot with one coordinate per joint")
    if len(names) != q.shape[1] - 7:
        raise TrajectoryFileError(f"{path}: /joints has {len(names)} joint names "
                                  f"for {q.shape[1] - 7} joint coordinates")
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
        raise TrajectoryFileError(f"{path}: /joints/q or /joints/v holds NaN or infinite values")
    if not np.all(np.diff(time) > 0):
        raise TrajectoryFileError(f"{path}: /time is not strictly increasing")
    if zmp_reference.shape != (n, 2) or com.shape != (n, 3):
        raise TrajectoryFileError(f"{path}: /zmp/reference or /com/position has the wrong shape")


def _contact_from_footsteps(f, side: str, time: np.ndarray) -> np.ndarray:
    """Support flags from ``/footsteps`` when ``/feet/<side>/contact`` is absent."""
    code = 1 if side == "left" else -1
    out = np.zeros(time.shape[0], bool)
    if "footsteps/t_land" not in f:
        return ~out
    sides = f["footsteps/side"][:]
    land, lift = f["footsteps/t_land"][:], f["footsteps/t_liftoff"][:]
    for s, a, b in zip(sides, land, lift):
        if int(s) == code:
            out |= (time >= a - 1e-9) & (time <= b + 1e-9)
    return out
