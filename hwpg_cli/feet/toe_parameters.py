"""The toe gait's parameters: the passive toe joint (robot file ``[toe]``, ``:toeparameters``) and the
shape of the heel-to-toe ZMP (``:toeslope``, ``:toehold``); see :mod:`hwpg_cli.feet.toe`."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass

import hwpg_cli.core  # noqa: F401  (registers :singlesupporttime and :stepheight, read by the toe feet)
from hwpg_cli.errors import RobotFileError
from hwpg_cli.language.registry import REGISTRY, Arg, CommandSpec, parameter
from hwpg_cli.robot.robot_file import RobotSpec

NAME = "toe feet"
DEFAULT_KP, DEFAULT_KD = 10.0, 5.0
DEFAULT_SLOPE, DEFAULT_HOLD = 0.4, 0.9
TOE_KEYS = ("position", "length", "kp", "kd")
#: the heel point of the ZMP reference is this far inside the sole's back edge [m]
HEEL_MARGIN = 0.01

# -- parameters ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class ToeParameters:
    """The passive toe joint and the toe gait's shape.

    Attributes:
        position: toe joint x in the sole frame [m].
        length: toe joint → toe tip [m]; the toe area is [position, position + length].
        kp: spring constant [N·m/rad]; kd: damper constant [N·m·s/rad].
        slope: share of the single support in which the ZMP moves from heel to toe.
        hold: where the ZMP stays on the toes, from the toe joint (0) to the tip (1).
        source: where position, length, kp and kd came from (for messages and the docs).
    """

    position: float
    length: float
    kp: float
    kd: float
    slope: float = DEFAULT_SLOPE
    hold: float = DEFAULT_HOLD
    source: str = "built-in"

    @property
    def tip(self) -> float:
        return self.position + self.length

    @property
    def zmp_point(self) -> float:
        """Where the ZMP stays during the toe-only phase [m, sole frame x]."""
        return self.position + self.hold * self.length


def robot_toe_table(spec: RobotSpec) -> dict[str, float]:
    """The ``[toe]`` table of a robot file (empty if it has none), checked."""
    try:
        data = tomllib.loads(spec.text) if spec.text else {}
    except tomllib.TOMLDecodeError:
        return {}
    t = data.get("toe")
    if t is None:
        return {}
    if not isinstance(t, dict):
        raise RobotFileError(f"{spec.source}: toe = {t!r} (expected a table [toe] with {', '.join(TOE_KEYS)})")
    unknown = sorted(set(t) - set(TOE_KEYS))
    if unknown:
        raise RobotFileError(f"{spec.source}: toe.{unknown[0]} is not a toe parameter (expected "
                             f"{', '.join(TOE_KEYS)})")
    out = {}
    for key in TOE_KEYS:
        if key in t:
            v = t[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise RobotFileError(f"{spec.source}: toe.{key} = {v!r} (expected a number)")
            out[key] = float(v)
    return out


def toe_parameters(spec: RobotSpec, values: dict, state=None) -> ToeParameters:
    """The toe parameters of a plan: ``:toeparameters`` over the robot file's ``[toe]`` over the built-ins.

    Args:
        spec: the robot file.
        values: the script's parameter values.
        state: the parsed script, to locate an error in ``:toeparameters`` (else a robot file error).
    """
    sole = spec.sole
    t = robot_toe_table(spec)
    pos = t.get("position", sole.xmax)
    length = t.get("length", sole.xmax - pos)
    kp, kd = t.get("kp", DEFAULT_KP), t.get("kd", DEFAULT_KD)
    source = f"{spec.source} [toe]" if t else "built-in (the sole's front edge)"
    script = values.get("toeparameters")
    if script is not None:
        pos, length, kp, kd = script
        source = ":toeparameters"
    p = ToeParameters(position=pos, length=length, kp=kp, kd=kd,
                      slope=values.get("toeslope", DEFAULT_SLOPE), hold=values.get("toehold", DEFAULT_HOLD),
                      source=source)
    heel = sole.xmin + HEEL_MARGIN
    problem = None
    if not (heel < p.position <= sole.xmax) or p.length < 0 or p.tip > sole.xmax + 1e-12:
        problem = (f"toe joint at x = {p.position:g} m with a toe of {p.length:g} m is not on the sole "
                   f"(expected {heel:g} < position <= {sole.xmax:g} and 0 <= length <= {sole.xmax:g} - position, "
                   "the sole frame's x range of the robot file's [sole])")
    elif p.kp <= 0 or p.kd <= 0:
        problem = f"toe kp = {p.kp:g}, kd = {p.kd:g} (expected both > 0)"
    if problem is not None:
        if script is not None and state is not None:
            raise state.error("toeparameters", f":toeparameters: {problem}")
        raise RobotFileError(f"{source}: {problem}")
    return p


REGISTRY.register(CommandSpec(
    name="toeparameters",
    args=(Arg("position", float, "m", minimum=-1.0, maximum=1.0), Arg("length", float, "m", minimum=0.0, maximum=1.0),
          Arg("Kp", float, "N.m/rad", positive=True, maximum=1e6),
          Arg("Kd", float, "N.m.s/rad", positive=True, maximum=1e6)),
    default=None,
    help="KajitaToe: the passive toe joint's x in the sole frame, its length to the toe tip, spring and damper; "
         "default: the robot file's [toe], else the sole's front edge, 0 m, 10, 5"), NAME)
parameter("toeslope", Arg("share", float, minimum=0.05, maximum=0.95), default=(DEFAULT_SLOPE,), handler=NAME,
          help="KajitaToe: share of the single support in which the ZMP moves from the heel to the toe (then it "
               "stays on the toe, heel lifted)")
parameter("toehold", Arg("share", float, minimum=0.0, maximum=1.0), default=(DEFAULT_HOLD,), handler=NAME,
          help="KajitaToe: where the ZMP stays on the toe, from the toe joint (0) to the toe tip (1)")
for _name in ("toeparameters", "toeslope", "toehold"):
    REGISTRY.handles(_name, "Kajita toe heuristic")
REGISTRY.handles("singlesupporttime", NAME)
REGISTRY.handles("stepheight", NAME)

