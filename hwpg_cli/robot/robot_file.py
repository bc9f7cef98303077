"""Robot files (``robots/*.toml``): parsed and checked into a :class:`RobotSpec`.

A robot file says what the pattern generator needs from a robot and nothing
else (see ``robots/talos.toml`` and ``docs/robots.md``). ``--robot NAME`` picks
a built-in file, ``--robot path.toml`` any file.

Model paths (``model.urdf``, ``model.srdf``) are absolute, relative to the robot
file's folder, or relative to example-robot-data's ``robots/`` folder (tried in
that order, :mod:`hwpg_cli.robot.model_paths`). The copy of the file stored in a
trajectory starts with ``base_dir = "<the robot file's folder>"`` so that it
finds the same files when it is read back.
"""

from __future__ import annotations

import json
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hwpg_cli.errors import RobotFileError
from hwpg_cli.robot.soles import SoleSpec, planning_soles, read_soles

DEFAULT_ROBOT = "talos"
SIDES = ("left", "right")
#: reference_pose of a robot file that gives the joint values itself
JOINT_VALUES_POSE = "joint values of the robot file"
#: walk parameters a robot file may set in its [walk] table (script commands without the colon)
WALK_KEYS = ("comheight", "singlesupporttime", "doublesupporttime", "stepheight", "previewcontroltime",
             "samplingperiod", "omega", "armparameters")
#: replay settings a robot file may set in its [replay] table (``hwpg simulate`` options left at their defaults)
REPLAY_KEYS = {"kp": float, "kd": float, "solver_iterations": int, "dt": float, "still_joints": str}
STILL_JOINTS = ("weld", "motor")

__all__ = ["ArmSwingSpec", "LegSpec", "RobotSpec", "SoleSpec", "load_robot_spec", "parse_robot_spec",
           "resolve_robot_path", "builtin_robot_names", "SIDES", "DEFAULT_ROBOT"]


def builtin_robot_dirs() -> list[Path]:
    """Folders holding the built-in robot files (package data ``hwpg_cli/robots``)."""
    d = Path(__file__).resolve().parent.parent / "robots"
    return [d] if d.is_dir() else []


def builtin_robot_names() -> list[str]:
    names: set[str] = set()
    for d in builtin_robot_dirs():
        names.update(p.stem for p in d.glob("*.toml"))
    return sorted(names)


@dataclass(frozen=True)
class LegSpec:
    """One leg of the robot file.

    Attributes:
        joints: leg joint names, hip to ankle (multibody robots).
        sole_frame: the model frame the sole is attached to (multibody robots).
        sole_offset: the sole frame in ``sole_frame``: translation [m] and roll, pitch, yaw [rad]
            (URDF convention), moved sideways to the middle of the sole rectangle.
        sole_position: initial sole position [m] (point-mass robots).
    """

    joints: tuple[str, ...] = ()
    sole_frame: str = ""
    sole_offset: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    sole_position: tuple[float, float, float] | None = None

    @property
    def has_offset(self) -> bool:
        return any(v != 0.0 for v in self.sole_offset)


@dataclass(frozen=True)
class ArmSwingSpec:
    """Joints that swing the hands along x, and the hand frames used to scale them."""

    left_joint: str
    right_joint: str
    left_hand_frame: str
    right_hand_frame: str


@dataclass(frozen=True)
class RobotSpec:
    """Everything a robot file says.

    Attributes:
        name: robot name.
        kind: ``"multibody"`` or ``"point-mass"``.
        source: the file it was read from.
        text: the file's full text (stored in the trajectory file), with ``base_dir``.
        urdf, srdf: model files as written (``srdf`` may be empty).
        base_dir: the folder relative model paths are tried in first.
        reference_pose: SRDF pose the walk starts from, or :data:`JOINT_VALUES_POSE`.
        reference_joints: joint name → value [rad or m] when the file gives the pose.
        zmp_start: where the ZMP chain starts: ``"com"``, the ground projection of the
            initial CoM (no start-up transient), or ``"origin"``, the world origin as in
            jrl-walkgen's tests.
        zmp_smoothing: the default of ``:zmpsmoothing`` on this robot (``"support"``, or
            ``"jrl-walkgen"`` on a robot that exists to reproduce jrl-walkgen's output).
        mass: [kg] point-mass robots only.
        com: initial CoM [m], point-mass robots only.
        sole: the support rectangle of each sole in its (centred) sole frame [m].
        soles: the rectangles as written, per side, in the frame + offset of the file [m].
        walk: default walk parameters (script command name → value), before the script's.
        replay: ``hwpg simulate`` settings that suit the robot (``solver_iterations`` …), used
            where the command line leaves them at their defaults.
    """

    name: str
    kind: str
    source: str
    text: str
    sole: SoleSpec
    description: str = ""
    urdf: str = ""
    srdf: str = ""
    base_dir: str = ""
    reference_pose: str = ""
    reference_joints: dict[str, float] = field(default_factory=dict)
    mass: float = 0.0
    com: tuple[float, float, float] | None = None
    legs: dict[str, LegSpec] = field(default_factory=dict)
    soles: dict[str, SoleSpec] = field(default_factory=dict)
    arm_swing: ArmSwingSpec | None = None
    zmp_start: str = "com"
    walk: dict[str, float] = field(default_factory=dict)
    replay: dict[str, float | str] = field(default_factory=dict)
    zmp_smoothing: str = "support"

    @property
    def multibody(self) -> bool:
        return self.kind == "multibody"


def resolve_robot_path(name_or_path: str) -> Path:
    """Map ``--robot NAME|path.toml`` to a file, or raise a one-line error."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.parent != Path(".") or p.exists():
        if not p.exists():
            raise RobotFileError(f"{p}: no such robot file (expected a robot .toml file or one of the built-in "
                                 f"robots: {', '.join(builtin_robot_names())})")
        if p.is_dir():
            raise RobotFileError(f"{p}: is a directory (expected a robot .toml file)")
        return p
    for d in builtin_robot_dirs():
        cand = d / f"{name_or_path}.toml"
        if cand.is_file():
            return cand
    raise RobotFileError(
        f"unknown robot {name_or_path!r} (expected a built-in robot: {', '.join(builtin_robot_names())}, "
        "or the path of a robot .toml file)")


def load_robot_spec(name_or_path: str = DEFAULT_ROBOT) -> RobotSpec:
    """Read and check a robot file by built-in name or path."""
    path = resolve_robot_path(name_or_path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RobotFileError(f"{path}: cannot read ({exc.strerror or exc})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        line, col = before.count(b"\n") + 1, exc.start - (before.rfind(b"\n") + 1) + 1
        raise RobotFileError(f"{path}:{line}:{col}: not UTF-8 text (expected a UTF-8 TOML robot file)") from None
    if not re.search(r"(?m)^\s*base_dir\s*=", text):
        # the stored copy must find the model files relative to this folder again
        text = f"base_dir = {json.dumps(str(path.resolve().parent))}  # added by hwpg: the robot file's folder\n" \
               + text
    return parse_robot_spec(text, str(path))


def parse_robot_spec(text: str, source: str = "<robot>") -> RobotSpec:
    """Parse the TOML text of a robot file (also used for the copy stored in HDF5 files)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RobotFileError(f"{source}: not valid TOML: {exc} (expected a TOML robot file like robots/talos.toml)") \
            from None
    r = _Reader(data, source)
    name = r.get("name", str)
    model = r.table("model")
    kind = r.get("model.kind", str, model)
    if kind not in ("multibody", "point-mass"):
        raise RobotFileError(f"{source}: model.kind = {kind!r} (expected 'multibody' or 'point-mass')")
    legs_t = r.table("legs")
    zmp_start = model.get("zmp_start", "com")
    if zmp_start not in ("com", "origin"):
        raise RobotFileError(f"{source}: model.zmp_start = {zmp_start!r} (expected 'com' or 'origin')")
    soles = read_soles(data, source)
    zmp_smoothing = model.get("zmp_smoothing", "support")
    if zmp_smoothing not in ("support", "jrl-walkgen"):
        raise RobotFileError(f"{source}: model.zmp_smoothing = {zmp_smoothing!r} (expected 'support' or 'jrl-walkgen')")
    common: dict[str, Any] = {"name": name, "kind": kind, "source": source, "text": text,
                              "description": data.get("description", ""), "zmp_start": zmp_start,
                              "walk": _walk(r, data), "replay": _replay(r, data), "soles": soles,
                              "zmp_smoothing": zmp_smoothing}
    if kind == "multibody":
        return _multibody(r, data, model, legs_t, soles, common)
    legs: dict[str, LegSpec] = {}
    for side in SIDES:
        t = r.table(f"legs.{side}", legs_t.get(side))
        x, y, z = r.vec(f"legs.{side}.sole_position", t, 3, "m")
        legs[side] = LegSpec(sole_position=(x, y, z))
    if soles["left"] != soles["right"]:
        raise RobotFileError(f"{source}: [sole.left] and [sole.right] differ (expected one [sole] rectangle for "
                             "a point-mass robot)")
    mass = r.get("model.mass", float, model)
    if mass <= 0:
        raise RobotFileError(f"{source}: model.mass = {mass} (expected > 0 kg)")
    com = r.vec("model.com", model, 3, "m")
    return RobotSpec(**common, sole=soles["left"], mass=mass, com=(com[0], com[1], com[2]), legs=legs)


def _multibody(r: _Reader, data: dict, model: dict, legs_t: dict, soles: dict[str, SoleSpec],
               common: dict[str, Any]) -> RobotSpec:
    source = r.source
    offsets: dict[str, tuple[float, ...]] = {}
    legs_raw: dict[str, tuple[tuple[str, ...], str]] = {}
    for side in SIDES:
        t = r.table(f"legs.{side}", legs_t.get(side))
        joints = r.get(f"legs.{side}.joints", list, t)
        if not joints or not all(isinstance(j, str) for j in joints):
            raise RobotFileError(f"{source}: legs.{side}.joints = {joints!r} (expected a list of joint names, "
                                 "hip to ankle)")
        legs_raw[side] = (tuple(joints), r.get(f"legs.{side}.sole_frame", str, t))
        xyz = r.vec(f"legs.{side}.sole_offset", t, 3, "m") if "sole_offset" in t else (0.0, 0.0, 0.0)
        rpy = r.vec(f"legs.{side}.sole_rpy", t, 3, "rad") if "sole_rpy" in t else (0.0, 0.0, 0.0)
        offsets[side] = xyz + rpy
    sole, centred = planning_soles(soles, offsets, source)
    legs = {s: LegSpec(joints=legs_raw[s][0], sole_frame=legs_raw[s][1], sole_offset=centred[s]) for s in SIDES}
    arm = None
    if "arm_swing" in data:
        a = r.table("arm_swing")
        arm = ArmSwingSpec(*(r.get(f"arm_swing.{k}", str, a) for k in
                             ("left_joint", "right_joint", "left_hand_frame", "right_hand_frame")))
    srdf = r.get("model.srdf", str, model) if "srdf" in model else ""
    pose = model.get("reference_pose")
    joints_pose: dict[str, float] = {}
    if isinstance(pose, dict):
        for k, v in pose.items():
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise RobotFileError(f"{source}: model.reference_pose.{k} = {v!r} (expected a joint value, "
                                     "a number [rad])")
            joints_pose[k] = float(v)
        pose_name = JOINT_VALUES_POSE
    elif pose is None:
        raise RobotFileError(f"{source}: missing key model.reference_pose (expected the name of an SRDF pose, or a "
                             "table of joint values [rad])")
    else:
        pose_name = r.get("model.reference_pose", str, model)
        if not srdf:
            raise RobotFileError(f"{source}: model.reference_pose = {pose_name!r} names an SRDF pose, but there is no "
                                 "model.srdf (expected model.srdf, or [model.reference_pose] with joint values)")
    base_dir = data.get("base_dir", "")
    if not isinstance(base_dir, str):
        raise RobotFileError(f"{source}: base_dir = {base_dir!r} (expected a folder name)")
    return RobotSpec(**common, urdf=r.get("model.urdf", str, model), srdf=srdf, base_dir=base_dir,
                     reference_pose=pose_name, reference_joints=joints_pose, legs=legs, sole=sole, arm_swing=arm)


def _walk(r: _Reader, data: dict) -> dict[str, float]:
    if "walk" not in data:
        return {}
    t = r.table("walk")
    out = {}
    for k in t:
        if k not in WALK_KEYS:
            raise RobotFileError(f"{r.source}: walk.{k} is not a walk parameter (expected one of: "
                                 f"{', '.join(WALK_KEYS)})")
        out[k] = r.get(f"walk.{k}", float, t)
    return out


def _replay(r: _Reader, data: dict) -> dict[str, float | str]:
    if "replay" not in data:
        return {}
    t = r.table("replay")
    out: dict[str, float | str] = {}
    for k in t:
        if k not in REPLAY_KEYS:
            raise RobotFileError(f"{r.source}: replay.{k} is not a replay setting (expected one of: "
                                 f"{', '.join(REPLAY_KEYS)})")
        v = r.get(f"replay.{k}", REPLAY_KEYS[k], t)
        if isinstance(v, str) and v not in STILL_JOINTS:
            raise RobotFileError(f"{r.source}: replay.{k} = {v!r} (expected one of: {', '.join(STILL_JOINTS)})")
        if not isinstance(v, str) and v <= 0:
            raise RobotFileError(f"{r.source}: replay.{k} = {v!r} (expected > 0)")
        out[k] = v
    return out


class _Reader:
    """Typed access to the TOML tree with one-line errors naming the key."""

    def __init__(self, data: dict, source: str):
        self.data, self.source = data, source

    def table(self, key: str, value: Any = None) -> dict:
        if value is None:
            value = self.data.get(key) if "." not in key else None
        if not isinstance(value, dict):
            raise RobotFileError(f"{self.source}: missing table [{key}] (expected the tables of robots/talos.toml "
                                 "or robots/hrp2-lipm.toml)")
        return value

    def get(self, key: str, typ: type, table: dict | None = None) -> Any:
        leaf = key.rsplit(".", 1)[-1]
        src = self.data if table is None else table
        if leaf not in src:
            what = {str: "a string", float: "a number", list: "a list"}.get(typ, typ.__name__)
            raise RobotFileError(f"{self.source}: missing key {key} (expected {what})")
        v = src[leaf]
        if typ is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if not isinstance(v, typ) or isinstance(v, bool):
            raise RobotFileError(f"{self.source}: {key} = {v!r} (expected {typ.__name__})")
        return v

    def vec(self, key: str, table: dict, n: int, units: str) -> tuple[float, ...]:
        v = self.get(key, list, table)
        if len(v) != n or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            raise RobotFileError(f"{self.source}: {key} = {v!r} (expected {n} numbers [{units}])")
        return tuple(float(x) for x in v)
