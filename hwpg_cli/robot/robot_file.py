"""Robot files (``robots/*.toml``): parsed and checked into a :class:`RobotSpec`.

A robot file says what the pattern generator needs from a robot and nothing
else (see ``robots/talos.toml``). ``--robot NAME`` picks a built-in file,
``--robot path.toml`` any file.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hwpg_cli.errors import RobotFileError

DEFAULT_ROBOT = "talos"
SIDES = ("left", "right")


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
        sole_frame: name of the sole frame in the model (multibody robots).
        sole_position: initial sole position [m] (point-mass robots).
    """

    joints: tuple[str, ...] = ()
    sole_frame: str = ""
    sole_position: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class SoleSpec:
    """The sole rectangle in the sole frame [m]."""

    xmin: float
    xmax: float
    ymin: float
    ymax: float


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
        text: the file's full text (stored in the trajectory file).
        urdf, srdf: model files relative to example-robot-data's ``robots/`` folder.
        reference_pose: SRDF pose the walk starts from.
        zmp_start: where the ZMP chain starts: ``"com"``, the ground projection of the
            initial CoM (no start-up transient), or ``"origin"``, the world origin as in
            jrl-walkgen's tests.
        mass: [kg] point-mass robots only.
        com: initial CoM [m], point-mass robots only.
    """

    name: str
    kind: str
    source: str
    text: str
    description: str = ""
    urdf: str = ""
    srdf: str = ""
    reference_pose: str = ""
    mass: float = 0.0
    com: tuple[float, float, float] | None = None
    legs: dict[str, LegSpec] = field(default_factory=dict)
    sole: SoleSpec | None = None
    arm_swing: ArmSwingSpec | None = None
    zmp_start: str = "com"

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
    sole_t = r.table("sole")
    sole = SoleSpec(*(r.get(f"sole.{k}", float, sole_t) for k in ("xmin", "xmax", "ymin", "ymax")))
    if not (sole.xmin < sole.xmax and sole.ymin < sole.ymax):
        raise RobotFileError(f"{source}: sole rectangle is empty (expected xmin < xmax and ymin < ymax)")
    legs: dict[str, LegSpec] = {}
    zmp_start = model.get("zmp_start", "com")
    if zmp_start not in ("com", "origin"):
        raise RobotFileError(f"{source}: model.zmp_start = {zmp_start!r} (expected 'com' or 'origin')")
    common: dict[str, Any] = {"name": name, "kind": kind, "source": source, "text": text,
                              "description": data.get("description", ""), "sole": sole, "zmp_start": zmp_start}
    if kind == "multibody":
        for side in SIDES:
            t = r.table(f"legs.{side}", legs_t.get(side))
            joints = r.get(f"legs.{side}.joints", list, t)
            if not joints or not all(isinstance(j, str) for j in joints):
                raise RobotFileError(f"{source}: legs.{side}.joints = {joints!r} (expected a list of joint names, "
                                     "hip to ankle)")
            legs[side] = LegSpec(joints=tuple(joints), sole_frame=r.get(f"legs.{side}.sole_frame", str, t))
        arm = None
        if "arm_swing" in data:
            a = r.table("arm_swing")
            arm = ArmSwingSpec(*(r.get(f"arm_swing.{k}", str, a) for k in
                                 ("left_joint", "right_joint", "left_hand_frame", "right_hand_frame")))
        return RobotSpec(**common, urdf=r.get("model.urdf", str, model), srdf=r.get("model.srdf", str, model),
                         reference_pose=r.get("model.reference_pose", str, model), legs=legs, arm_swing=arm)
    for side in SIDES:
        t = r.table(f"legs.{side}", legs_t.get(side))
        legs[side] = LegSpec(sole_position=r.vec3(f"legs.{side}.sole_position", t))
    mass = r.get("model.mass", float, model)
    if mass <= 0:
        raise RobotFileError(f"{source}: model.mass = {mass} (expected > 0 kg)")
    return RobotSpec(**common, mass=mass, com=r.vec3("model.com", model), legs=legs)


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

    def vec3(self, key: str, table: dict) -> tuple[float, float, float]:
        v = self.get(key, list, table)
        if len(v) != 3 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            raise RobotFileError(f"{self.source}: {key} = {v!r} (expected 3 numbers [m])")
        return (float(v[0]), float(v[1]), float(v[2]))
