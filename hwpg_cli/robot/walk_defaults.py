"""A robot file's ``[walk]`` table: walk parameters that suit the robot, before the script's.

A script written for any robot (``commands/walk-forward.txt``) says only how to
walk; the robot file may say the CoM height, step times and step height its
legs and joint limits need (``robots/g1.toml``). The script and ``--set``
override them. Each value is converted and range-checked by its command's own
schema, as if the script had written it.
"""

from __future__ import annotations

from hwpg_cli.errors import RobotFileError, ScriptError
from hwpg_cli.language.parser import ScriptState, new_state
from hwpg_cli.language.registry import REGISTRY
from hwpg_cli.language.tokens import Location, Token
from hwpg_cli.robot.robot_file import RobotSpec


def walk_defaults_state(spec: RobotSpec, file: str) -> ScriptState:
    """A fresh script state for ``file`` holding the registry's defaults, then the robot file's ``[walk]``.

    Raises:
        RobotFileError: (exit 2) a ``[walk]`` value its command refuses.
    """
    state = new_state(file)
    for name, value in spec.walk.items():
        cmd = REGISTRY.get(name)
        if len(cmd.args) != 1:
            raise RobotFileError(f"{spec.source}: walk.{name}: :{name} takes {len(cmd.args)} values (expected a "
                                 "one-value parameter)")
        loc = Location(f"{spec.source}:walk.{name}", 0, 0)
        try:
            converted = tuple(a.convert(Token(repr(value), loc), cmd.name) for a in cmd.args)
        except ScriptError as exc:
            raise RobotFileError(f"{spec.source}: walk.{name} = {value!r}: {exc.detail}") from None
        state.values[cmd.name] = converted[0] if len(converted) == 1 else converted
    return state
