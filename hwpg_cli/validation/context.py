"""What the checks read: the plan's datasets and attributes, the thresholds, the model.

The data come either from a trajectory file (:func:`inputs_from_file`) or from
what ``hwpg plan`` has in memory (:func:`inputs_from_datasets`); in both cases a
mapping ``"group/name" → array`` with the paths of ``docs/hdf5.md`` and a flat
mapping of attributes: the root attributes under their names, group attributes
under ``"group/attribute"`` (``"footsteps/sole_xmin"``, ``"joints/legs"``).
"""

from __future__ import annotations

import functools
import json
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from hwpg_cli.geometry.polygons import rectangle_corners, world_corners
from hwpg_cli.geometry.rotations import quat_to_matrix
from hwpg_cli.io.reading import text
from hwpg_cli.robot.robot_file import SIDES

#: datasets the checks read when present (everything else in a file is ignored)
INPUT_DATASETS = (
    "time", "zmp/reference", "zmp/multibody", "com/position",
    "feet/left/position", "feet/left/orientation", "feet/left/contact",
    "feet/right/position", "feet/right/orientation", "feet/right/contact",
    "feet/left/toe_angle", "feet/left/toe_joint", "feet/right/toe_angle", "feet/right/toe_joint",
    "joints/q", "joints/v", "joints/limits/lower", "joints/limits/upper", "joints/limits/velocity",
)
#: groups whose attributes the checks read
INPUT_GROUPS = ("footsteps", "joints")


@dataclass(frozen=True)
class Thresholds:
    """The limits the checks compare with (defaults documented in ``docs/validate.md``).

    Attributes:
        zmp_margin: smallest allowed distance of the ZMP inside the support polygon's edge [m].
        joint_position_tolerance: how far a joint may be beyond a limit [rad] (rounding only:
            a joint exactly on its limit, like Talos's grippers in half-sitting, passes).
        joint_velocity_margin: smallest allowed ``limit − |v|`` [rad/s].
        sliding: largest allowed motion of a sole corner while the foot is in contact [m].
        ground: how far a sole corner may go below the ground (z = 0) [m].
        feet_tracking: largest allowed distance between a sole corner of the forward
            kinematics of ``/joints/q`` and the same corner of ``/feet`` [m].
        reach: largest allowed hip–ankle distance as a fraction of the leg length [-].
        collision_distance: the legs' collision hulls must stay farther apart than this [m].
        collision_stride: 1: every collision pair at every sample (exhaustive); any other
            value: conservative advancement (validation/advancement.py), same collisions and minimum.
    """

    zmp_margin: float = 0.0
    joint_position_tolerance: float = 1e-9
    joint_velocity_margin: float = 0.0
    sliding: float = 1e-6
    ground: float = 1e-6
    feet_tracking: float = 1e-4
    reach: float = 1.0
    collision_distance: float = 0.0
    collision_stride: int = 5


class ModelUnavailable(Exception):
    """The checks that need the robot model cannot run (the message says why)."""


@dataclass(frozen=True, eq=False)
class Foot:
    """One sole frame over the plan: (N, 3) position [m], (N, 3, 3) rotation, (N,) contact."""

    side: str
    position: np.ndarray
    rotation: np.ndarray
    contact: np.ndarray


class CheckContext:
    """The inputs of one validation run, with the derived quantities computed once.

    Args:
        data: ``"group/name" → array`` (or objects with a ``values`` array, like
            :class:`hwpg_cli.io.trajectory_file.Dataset`).
        attrs: root attributes, plus group attributes as ``"group/attribute"``.
        robot: the :class:`~hwpg_cli.robot.multibody.MultibodyRobot` of the plan, or None
            to build it from the ``robot_file`` attribute when a check needs it.
        thresholds: the limits.
    """

    def __init__(self, data: Mapping[str, Any], attrs: Mapping[str, Any], robot=None,
                 thresholds: Thresholds | None = None):
        self.data = {k: np.asarray(getattr(v, "values", v)) for k, v in data.items()}
        self.attrs = dict(attrs)
        self.thresholds = thresholds or Thresholds()
        self._robot = robot
        self._cache: dict[str, Any] = {}
        #: costs shared by several checks [s] (model loading, forward kinematics …)
        self.shared_costs: dict[str, float] = {}
        self.time = np.asarray(self.data["time"], dtype=float)
        self.n = self.time.shape[0]

    # -- plain access ---------------------------------------------------------------------------
    def has(self, *paths: str) -> bool:
        return all(p in self.data for p in paths)

    def __getitem__(self, path: str) -> np.ndarray:
        return self.data[path]

    def attr(self, name: str, default: Any = None) -> Any:
        v = self.attrs.get(name, default)
        if isinstance(v, bytes):
            v = text(v)
        if isinstance(v, np.generic):
            v = v.item()
        return v

    @property
    def multibody(self) -> bool:
        return bool(self.attr("multibody", False)) and self.has("joints/q")

    @property
    def period(self) -> float:
        t = self.attr("control_period")
        if t:
            return float(t)
        return float(self.time[1] - self.time[0]) if self.n > 1 else 0.0

    def at(self, k: int) -> float:
        return float(self.time[k]) if 0 <= k < self.n else float("nan")

    def sole_rectangle(self) -> tuple[float, float, float, float] | None:
        keys = [f"footsteps/sole_{k}" for k in ("xmin", "xmax", "ymin", "ymax")]
        if not all(k in self.attrs for k in keys):
            return None
        return tuple(float(self.attr(k)) for k in keys)  # type: ignore[return-value]

    def sole_corners_local(self) -> np.ndarray | None:
        rect = self.sole_rectangle()
        return None if rect is None else rectangle_corners(*rect)

    def foot(self, side: str) -> Foot:
        key = f"foot/{side}"
        if key not in self._cache:
            p = np.asarray(self.data[f"feet/{side}/position"], dtype=float)
            o = self.data.get(f"feet/{side}/orientation")
            R = quat_to_matrix(o) if o is not None else np.broadcast_to(np.eye(3), (p.shape[0], 3, 3))
            c = self.data.get(f"feet/{side}/contact")
            c = np.asarray(c, dtype=bool) if c is not None else np.zeros(p.shape[0], dtype=bool)
            self._cache[key] = Foot(side, p, R, c)
        return self._cache[key]

    def foot_points(self, side: str) -> tuple[np.ndarray, np.ndarray] | None:
        """The outline of a foot and which of its points bear on the ground while it is in contact.

        Returns ``(points, bears)``: (N, P, 3) world points [m] and (N, P) bool. A rigid sole
        gives its four rectangle corners, all bearing. A foot with a passive toe joint
        (``toe_angle`` and ``toe_joint`` in ``/feet/<side>``, the toe gait) gives six: the heel
        corners, the toe joint line's ends and the toe tip's ends, the toe segment turned back by
        ``toe_angle`` relative to the sole; on its toes (``toe_angle`` > 0) the heel bears no load.
        None without a sole rectangle.
        """
        key = f"points/{side}"
        if key in self._cache:
            return self._cache[key]
        rect = self.sole_rectangle()
        f = self.foot(side)
        toe = self.data.get(f"feet/{side}/toe_joint")
        angle = self.data.get(f"feet/{side}/toe_angle")
        out: tuple[np.ndarray, np.ndarray] | None
        if rect is None:
            out = None
        elif toe is None or angle is None:
            pts = world_corners(f.position, f.rotation, rectangle_corners(*rect))
            out = (pts, np.ones(pts.shape[:2], dtype=bool))
        else:
            xmin, _, ymin, ymax = rect
            xj, length = (float(v) for v in np.asarray(toe, dtype=float)[:2])
            phi = np.asarray(angle, dtype=float)
            local = np.zeros((self.n, 6, 3))
            local[:, 0:2, 0], local[:, 2:4, 0] = xmin, xj
            local[:, 4:6, 0] = xj + length * np.cos(phi)[:, None]
            local[:, 4:6, 2] = length * np.sin(phi)[:, None]
            local[:, 0::2, 1], local[:, 1::2, 1] = ymin, ymax
            pts = f.position[:, None, :] + np.einsum("nij,ncj->nci", f.rotation, local)
            bears = np.ones((self.n, 6), dtype=bool)
            bears[:, 0:2] = (phi <= 0.0)[:, None]
            out = (pts, bears)
        self._cache[key] = out
        return out

    def joint_names(self) -> list[str]:
        names = self.attrs.get("joints/joint_names")
        return [text(n) for n in names] if names is not None else []

    def leg_joints(self) -> dict[str, list[str]]:
        legs = self.attr("joints/legs")
        if legs:
            try:
                return {s: list(v) for s, v in json.loads(legs).items()}
            except (ValueError, AttributeError):
                pass
        return {}

    # -- the model --------------------------------------------------------------------------------
    def robot(self):
        """The multibody robot of the plan, or raise :class:`ModelUnavailable`."""
        if "robot" in self._cache:
            r = self._cache["robot"]
            if isinstance(r, ModelUnavailable):
                raise r
            return r
        t0 = time.perf_counter()
        try:
            r = self._robot if self._robot is not None else _robot_from_text(str(self.attr("robot_file", "")))
            if self._robot is None:
                self.shared_costs["robot model"] = time.perf_counter() - t0
            names = self.joint_names()
            if names and names != r.joint_names():
                raise ModelUnavailable(f"the model's joints ({len(r.joint_names())}) are not the file's "
                                       f"({len(names)})")
        except ModelUnavailable as exc:
            self._cache["robot"] = exc
            raise
        self._cache["robot"] = r
        return r

    def kinematics(self) -> Kinematics:
        """Forward kinematics of ``/joints/q`` for every sample (computed once)."""
        if "kinematics" not in self._cache:
            self.keep_kinematics(Kinematics.compute(self.robot(), np.asarray(self.data["joints/q"], float)))
        return self._cache["kinematics"]

    def has_kinematics(self) -> bool:
        return "kinematics" in self._cache

    def forget_kinematics(self) -> None:
        """Let the kinematics go once the checks that use them ran (computed again if asked for)."""
        self._cache.pop("kinematics", None)

    def keep_kinematics(self, kin: Kinematics) -> None:
        """Keep ``kin`` (computed by a check that ran the forward kinematics anyway) for the others."""
        self.shared_costs[f"forward kinematics ({self.n} samples)"] = kin.seconds
        self._cache["kinematics"] = kin


@dataclass(frozen=True, eq=False)
class Kinematics:
    """Per-sample placements from forward kinematics of ``/joints/q``.

    Attributes:
        sole_position, sole_rotation: ``{side: (N, 3) [m]}``, ``{side: (N, 3, 3)}``.
        parent_position, parent_rotation: the same for the joint each leg hangs from.
        seconds: cost of the forward-kinematics loop [s].
    """

    sole_position: dict[str, np.ndarray]
    sole_rotation: dict[str, np.ndarray]
    parent_position: dict[str, np.ndarray]
    parent_rotation: dict[str, np.ndarray]
    parent_joint: dict[str, int]
    seconds: float

    @classmethod
    def compute(cls, robot, q: np.ndarray) -> Kinematics:
        from hwpg_cli.dynamics.batched import chunks, placements
        from hwpg_cli.dynamics.tree import frozen, kinematic_tree

        t0 = time.perf_counter()
        # forward kinematics batched over samples (dynamics/batched.py), the still joints welded
        tree = frozen(kinematic_tree(robot.model), q)
        out = KinematicsAccumulator(robot, q.shape[0])
        for c in chunks(q.shape[0]):
            out.add(c, placements(tree, np.ascontiguousarray(q[c].T)), tree)
        return out.result(time.perf_counter() - t0)


class KinematicsAccumulator:
    """Builds :class:`Kinematics` from the placements of the joints, chunk by chunk (any check
    that runs the batched forward kinematics of ``/joints/q`` can hand them on).

    Args:
        robot: the multibody robot; n: samples.
    """

    def __init__(self, robot, n: int):
        model = robot.model
        self.n, self.filled, self.seconds = n, 0, 0.0
        self.frames = {s: model.frames[robot.legs[s].sole_frame_id] for s in SIDES}
        self.parents = {s: int(model.parents[robot.legs[s].joint_ids[0]]) for s in SIDES}
        self.sp = {s: np.empty((n, 3)) for s in SIDES}
        self.sr = {s: np.empty((n, 3, 3)) for s in SIDES}
        self.pp = {s: np.empty((n, 3)) for s in SIDES}
        self.pr = {s: np.empty((n, 3, 3)) for s in SIDES}

    def add(self, c: slice, f, tree) -> None:
        """The placements ``f`` (:class:`~hwpg_cli.dynamics.batched.Frames`) of the samples ``c``,
        from the :func:`~hwpg_cli.dynamics.tree.frozen` tree ``tree``."""
        from hwpg_cli.dynamics.batched import joint_placement, rotate_fixed, times_fixed

        t0 = time.perf_counter()
        for s in SIDES:
            R, p = joint_placement(f, tree, int(self.frames[s].parentJoint))
            M = self.frames[s].placement
            self.sr[s][c] = np.moveaxis(times_fixed(R, np.asarray(M.rotation)), 2, 0)
            self.sp[s][c] = (rotate_fixed(R, np.asarray(M.translation)) + p).T
            R, p = joint_placement(f, tree, self.parents[s])
            self.pr[s][c], self.pp[s][c] = np.moveaxis(R, 2, 0), p.T
        self.filled += c.stop - c.start
        self.seconds += time.perf_counter() - t0

    def result(self, seconds: float | None = None) -> Kinematics:
        """The placements handed on; ``seconds``: what they cost [s] (default: what :meth:`add` did)."""
        seconds = self.seconds if seconds is None else seconds
        if self.filled != self.n:
            raise ValueError(f"forward kinematics of {self.filled} samples of {self.n}")
        return Kinematics(self.sp, self.sr, self.pp, self.pr, self.parents, seconds)


@functools.lru_cache(maxsize=4)
def _robot_from_text(text: str):
    from hwpg_cli.errors import HwpgError
    from hwpg_cli.robot.multibody import MultibodyRobot
    from hwpg_cli.robot.robot_file import parse_robot_spec

    if not text.strip():
        raise ModelUnavailable("the file has no robot_file attribute")
    try:
        spec = parse_robot_spec(text, "robot_file attribute")
        if not spec.multibody:
            raise ModelUnavailable(f"robot {spec.name!r} has no multibody model")
        return MultibodyRobot(spec)
    except HwpgError as exc:
        raise ModelUnavailable(f"cannot load the robot model ({exc})") from None
    except ImportError as exc:
        raise ModelUnavailable(f"cannot load the robot model ({exc})") from None


# -- building the inputs ------------------------------------------------------------------------

def flatten_attrs(root_attrs: Mapping[str, Any], group_attrs: Mapping[str, Mapping[str, Any]] | None = None
                  ) -> dict[str, Any]:
    """Root attributes plus ``{"group": {name: value}}`` as one mapping with ``"group/name"`` keys."""
    out = dict(root_attrs)
    for group, attrs in (group_attrs or {}).items():
        for k, v in attrs.items():
            out[f"{group.strip('/')}/{k}"] = v
    return out


def inputs_from_datasets(datasets: Mapping[str, Any], root_attrs: Mapping[str, Any],
                         group_attrs: Mapping[str, Mapping[str, Any]] | None = None
                         ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """``(data, attrs)`` for :func:`run_checks` from what ``hwpg plan`` writes.

    Args:
        datasets: ``"group/name" → Dataset`` (as passed to ``write_trajectory``).
        root_attrs: the root attributes.
        group_attrs: ``"group" → {attribute: value}`` (``footsteps``, ``joints``).
    """
    data = {k: np.asarray(getattr(v, "values", v)) for k, v in datasets.items() if k in INPUT_DATASETS}
    return data, flatten_attrs(root_attrs, group_attrs)


def inputs_from_file(f) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """``(data, attrs)`` for :func:`run_checks` from an open h5py file (see ``open_trajectory``)."""
    data = {k: f[k][()] for k in INPUT_DATASETS if k in f}
    groups = {g: dict(f[g].attrs) for g in INPUT_GROUPS if g in f}
    return data, flatten_attrs(dict(f.attrs), groups)
