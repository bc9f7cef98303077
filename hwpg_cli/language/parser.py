"""Parse a command script into a :class:`ScriptState` through the registry.

The parser knows no command: it looks every ``:name`` up in the registry,
converts the arguments by the command's schema and lets the command put its
values into the state. Strategies read the state afterwards.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hwpg_cli.errors import ScriptError
from hwpg_cli.language.registry import REGISTRY, CommandRegistry, CommandSpec, UnknownCommand
from hwpg_cli.language.tokens import Location, RawCommand, Token, decode_script, group_commands, tokenize

MAX_SCRIPT_BYTES = 64 * 1024 * 1024


@dataclass(frozen=True)
class StepInstruction:
    """A step command in the order written: ``stepseq``, ``supportfoot``, ``arc``, ``lastsupport``.

    Attributes:
        kind: which command.
        values: its converted arguments.
        loc: where it was written.
        walkmode: the walk mode in force when it was written.
        arg_locs: where each of its values was written.
    """

    kind: str
    values: tuple
    loc: Location
    walkmode: int = 0
    arg_locs: tuple[Location, ...] = ()
    cmd_loc: Location | None = None


@dataclass
class ScriptState:
    """What a script has said so far: parameter values and the walk's step instructions.

    Attributes:
        file: the script's name, for error messages.
        values: parameter name → value (one value, or a tuple of several).
        origin: parameter name → where it was last set (defaults have none).
        steps: the step instructions of the walk being built.
        finished: True once ``:finish`` (or a self-finishing ``:stepseq``) ended the walk.
        walk_loc: where the walk was started, for errors about it.
        extra: free room for strategies' own state (keyed by strategy).
        arg_locs, cmd_loc: while a command applies itself, where each of its arguments
            and the command itself were written (an ``apply`` that stores many values
            keeps them for later errors).
    """

    file: str
    values: dict[str, Any]
    origin: dict[str, Location] = field(default_factory=dict)
    steps: list[StepInstruction] = field(default_factory=list)
    finished: bool = False
    walk_loc: Location | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    arg_locs: tuple[Location, ...] = ()
    cmd_loc: Location | None = None

    def set(self, name: str, value: Any, loc: Location) -> None:
        self.values[name] = value
        self.origin[name] = loc

    def where(self, name: str) -> Location:
        """Where a parameter was set, for cross-parameter errors."""
        return self.origin.get(name, Location(self.file, 0, 0))

    def error(self, name: str, message: str, because_of: str | None = None) -> ScriptError:
        """A located error about parameter ``name``.

        If ``name`` kept its default, the error is located at ``because_of`` (the
        parameter whose value made the default wrong), else at the first line.
        """
        loc = self.origin.get(name)
        if loc is not None:
            return loc.error(message)
        cause = self.origin.get(because_of) if because_of else None
        if cause is not None:
            return cause.error(f"{message} (the default :{name}, with :{because_of} set here)")
        return Location(self.file, 1, 1).error(f"{message} (default value of :{name})")

    def add_step(self, instr: StepInstruction) -> None:
        if self.finished:
            raise instr.loc.error(
                f":{instr.kind} after the walk was finished at line {self.walk_loc.line if self.walk_loc else 0} "
                "(expected one walk per script: plan each walk from its own script)")
        if not self.steps:
            self.walk_loc = instr.loc
        self.steps.append(instr)


def new_state(file: str, registry: CommandRegistry = REGISTRY) -> ScriptState:
    """A fresh state holding every registered default (the core parameters' at least).

    The core's commands (its parameters, the step commands) are registered here at the latest, so
    that a script's walk parses without the pipeline or any strategy loaded.
    """
    import hwpg_cli.core  # noqa: F401  (registers hwpg_cli.core.parameters and .step_commands on import)

    return ScriptState(file=file, values=registry.defaults())


def read_script(path: str | Path) -> tuple[str, str]:
    """Return (display name, text) of a script file, or raise a one-line error."""
    p = Path(path)
    name = str(path)
    if not p.exists():
        raise ScriptError("no such file (expected a command script)", file=name, line=0, col=0)
    if p.is_dir():
        raise ScriptError("is a directory (expected a command script file)", file=name, line=0, col=0)
    if not p.is_file():  # reading a FIFO or a device would block or never end
        raise ScriptError("is not a regular file (expected a command script file)", file=name, line=0, col=0)
    try:
        size = p.stat().st_size
        if size > MAX_SCRIPT_BYTES:
            raise ScriptError(f"{size} bytes is too large for a command script (expected at most "
                              f"{MAX_SCRIPT_BYTES // (1024 * 1024)} MiB)", file=name, line=0, col=0)
        data = p.read_bytes()
    except OSError as exc:
        raise ScriptError(f"cannot read ({exc.strerror or exc})", file=name, line=0, col=0) from None
    return name, decode_script(data, name)


def parse_text(text: str, file: str, registry: CommandRegistry = REGISTRY,
               state: ScriptState | None = None) -> ScriptState:
    """Parse script text into a state (a fresh one, or ``state`` to continue it)."""
    state = new_state(file, registry) if state is None else state
    commands = group_commands(tokenize(text, file), file)
    if not commands:
        raise ScriptError("empty script (expected commands such as ':stepseq 0.0 -0.095 0.0 …')",
                          file=file, line=1, col=1)
    for cmd in commands:
        execute(cmd, state, registry)
    return state


def execute(cmd: RawCommand, state: ScriptState, registry: CommandRegistry = REGISTRY) -> None:
    """Convert one command's arguments by its schema and apply it to the state."""
    try:
        spec = registry.get(cmd.name)
    except UnknownCommand:
        near = registry.suggest(cmd.name)
        hint = f"; did you mean {', '.join(':' + n for n in near)}?" if near else ""
        raise cmd.loc.error(f"unknown command ':{cmd.name}' (expected one of the commands listed by "
                            f"'hwpg commands'){hint}") from None
    values = convert_args(spec, cmd.args, cmd, state)
    # A value is blamed where it was written, the command where it has no argument.
    loc = cmd.args[0].loc if cmd.args else cmd.loc
    if spec.apply is None:
        state.set(spec.name, values[0] if len(values) == 1 else values, loc)
    else:
        state.arg_locs, state.cmd_loc = tuple(t.loc for t in cmd.args), cmd.loc
        try:
            spec.apply(state, values, loc)
        finally:
            state.arg_locs, state.cmd_loc = (), None


def convert_args(spec: CommandSpec, args: tuple[Token, ...], cmd: RawCommand, state: ScriptState) -> tuple:
    schema = spec.group_schema(state) if spec.group_schema else spec.args
    if spec.repeat:
        k = len(schema)
        if not args or len(args) % k:
            names = " ".join(a.name for a in schema)
            got = len(args)
            at = args[(got // k) * k].loc if args and got % k else cmd.end
            raise at.error(f":{spec.name}: {got} argument{'s' if got != 1 else ''} "
                           f"(expected groups of {k}: {names}, at least one group)")
        return tuple(schema[i % k].convert(tok, spec.name) for i, tok in enumerate(args))
    if len(args) != len(schema):
        expected = " ".join(a.describe() for a in schema) or "no argument"
        at = args[len(schema)].loc if len(args) > len(schema) else cmd.end
        raise at.error(f":{spec.name} takes {len(schema)} argument{'s' if len(schema) != 1 else ''}, "
                       f"got {len(args)} (expected :{spec.name} {expected})")
    return tuple(a.convert(tok, spec.name) for a, tok in zip(schema, args))


def parse_override(text: str, index: int, state: ScriptState, registry: CommandRegistry = REGISTRY) -> None:
    """Apply ``--set name=value[,value…]`` after the script, with the same validation.

    Errors are located as ``--set:INDEX:COL`` (the INDEX-th ``--set`` option).
    """
    file = "--set"
    if "=" not in text:
        raise ScriptError(f"{text!r} (expected name=value, e.g. stepheight=0.05)", file=file, line=index, col=1)
    name, _, rest = text.partition("=")
    name = name.strip().lstrip(":")
    start = len(text) - len(rest)
    toks = tuple(Token(m.group(), Location(file, index, start + m.start() + 1))
                 for m in re.finditer(r"[^\s,]+", rest))
    raw = RawCommand(name, Location(file, index, 1), toks, Location(file, index, len(text) + 1))
    try:
        spec = registry.get(name)
    except UnknownCommand:
        near = registry.suggest(name)
        hint = f"; did you mean {', '.join(near)}?" if near else ""
        raise ScriptError(f"unknown parameter {name!r} (expected a command name listed by 'hwpg commands'){hint}",
                          file=file, line=index, col=1) from None
    if spec.default is None:
        raise ScriptError(f":{spec.name} is not a parameter (expected a command with a value, e.g. stepheight)",
                          file=file, line=index, col=1)
    execute(raw, state, registry)
