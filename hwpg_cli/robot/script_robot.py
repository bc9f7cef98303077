"""``:robot NAME``: the robot a command script is written for.

A script may declare its robot (a built-in name, or a robot ``.toml`` file
relative to the script's folder); ``hwpg plan`` plans it on that robot unless
``--robot`` is given, so a batch over scripts for different robots plans
each on its own. The planning pipeline itself ignores the command.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from hwpg_cli.errors import RobotFileError, ScriptError
from hwpg_cli.language.registry import REGISTRY, Arg, parameter
from hwpg_cli.language.tokens import Location, group_commands, tokenize
from hwpg_cli.robot.robot_file import DEFAULT_ROBOT, RobotSpec, load_robot_spec

HANDLER = "hwpg plan"
NAME = "robot"

parameter(NAME, Arg("name", str), default=None, handler=HANDLER,
          help="the robot the script is written for: a built-in robot (talos, hrp2-lipm) or a robot .toml "
               "file, relative to the script's folder; hwpg plan uses it unless --robot is given")


@dataclass(frozen=True)
class DeclaredRobot:
    """A script's ``:robot`` and where it was written."""

    name: str
    loc: Location


def declared_robot(text: str, file: str) -> DeclaredRobot | None:
    """The last ``:robot`` of the script text, or None (also when the script does not parse:
    planning it reports that error, at its place)."""
    try:
        commands = group_commands(tokenize(text, file), file)
    except ScriptError:
        return None
    spec = REGISTRY.get(NAME)
    found = None
    for cmd in commands:
        if cmd.name in (NAME, *spec.aliases) and len(cmd.args) == 1:
            found = DeclaredRobot(cmd.args[0].text, cmd.args[0].loc)
    return found


def script_robot_spec(script: str, text: str, option: str | None, cache: dict[str, RobotSpec]) -> RobotSpec:
    """The robot to plan ``script`` on: ``--robot`` if given, else its ``:robot``, else the default.

    ``cache`` maps resolved names to robot files already read (one read per robot in a batch).

    Raises:
        RobotFileError: ``--robot`` names no robot.
        ScriptError: the script's ``:robot`` names no robot (located at its argument).
    """
    declared = None if option is not None else declared_robot(text, script)
    if declared is None:
        name = option or DEFAULT_ROBOT
    elif declared.name.endswith(".toml") and not Path(declared.name).is_absolute():
        name = str(Path(script).parent / declared.name)
    else:
        name = declared.name
    if name not in cache:
        try:
            cache[name] = load_robot_spec(name)
        except RobotFileError as exc:
            if declared is None:
                raise
            raise declared.loc.error(f":robot {declared.name}: {exc}") from None
    return cache[name]


def robots_of_scripts(scripts: list[str], option: str | None) -> tuple[RobotSpec, dict[str, RobotSpec]]:
    """The default robot (``--robot``, else talos) and the robot of each script that can be read.

    A script that cannot be read is left out: planning it reports that error as its own.
    """
    from hwpg_cli.language.parser import read_script

    cache: dict[str, RobotSpec] = {}
    default = load_robot_spec(option or DEFAULT_ROBOT)  # a bad --robot is one error, not one per job
    cache[option or DEFAULT_ROBOT] = default
    specs = {}
    for script in dict.fromkeys(scripts):
        try:
            _, text = read_script(script)
        except ScriptError:
            continue
        specs[script] = script_robot_spec(script, text, option, cache)
    return default, specs
