"""The command registry: the paper's plugin mechanism, in Python.

Each strategy registers the ``:commands`` it understands (name, argument
schema with units, default, one-line help). One command may be handled by
several strategies, as in jrl-walkgen's name → plugin multimap: the command
stores its value once, and every strategy that declared it reads it. The
registry lists itself for ``hwpg commands``, ``docs/commands.md`` and the
"did you mean" of error messages.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from hwpg_cli.language.tokens import Location, Token, read_number


@dataclass(frozen=True)
class Arg:
    """One argument of a command.

    Attributes:
        name: argument name in help and errors.
        kind: ``float``, ``int`` or ``str``.
        units: e.g. ``"m"``, ``"s"``, ``"deg"``; ``""`` when unitless.
        minimum, maximum: inclusive bounds, or None.
        positive: the value must be > 0.
        choices: allowed strings (for ``str``), or a callable returning them
            (strategy names known only once every plugin has registered).
        one_of: the allowed values of an ``int`` (e.g. a side: -1 or 1), or None.
    """

    name: str
    kind: type = float
    units: str = ""
    minimum: float | None = None
    maximum: float | None = None
    positive: bool = False
    choices: Sequence[str] | Callable[[], Sequence[str]] | None = None
    one_of: tuple[int, ...] | None = None

    def describe(self) -> str:
        unit = f" [{self.units}]" if self.units else ""
        return f"{self.name}{unit}"

    def expected(self) -> str:
        if self.kind is str:
            ch = self.choices() if callable(self.choices) else self.choices
            return "one of " + ", ".join(ch) if ch else "a word"
        if self.one_of is not None:
            return " or ".join(str(v) for v in self.one_of) + (f" [{self.units}]" if self.units else "")
        what = "an integer" if self.kind is int else "a number"
        if self.positive:
            what += " > 0"
        if self.minimum is not None and self.maximum is not None:
            what += f" in [{_fmt(self.minimum)}, {_fmt(self.maximum)}]"
        elif self.minimum is not None:
            what += f" ≥ {_fmt(self.minimum)}"
        elif self.maximum is not None:
            what += f" ≤ {_fmt(self.maximum)}"
        return what + (f" [{self.units}]" if self.units else "")

    def convert(self, tok: Token, command: str) -> Any:
        """Convert one token, or raise a located error saying what was expected."""
        text = tok.text
        where = f":{command} {self.name}"
        if self.kind is str:
            ch = self.choices() if callable(self.choices) else self.choices
            if ch and text not in ch:
                near = difflib.get_close_matches(text, list(ch), n=2, cutoff=0.5)
                hint = f"; did you mean {' or '.join(near)}?" if near else ""
                raise tok.loc.error(f"{where}: unknown value {text!r} (expected {self.expected()}){hint}")
            return text
        value = read_number(text, integer=self.kind is int)
        if value is None:
            raise tok.loc.error(f"{where}: {text!r} is not {'an integer' if self.kind is int else 'a number'} "
                                f"(expected {self.expected()})")
        if not math.isfinite(value):
            raise tok.loc.error(f"{where}: {text} is not finite (expected {self.expected()})")
        if (self.positive and value <= 0) or (self.minimum is not None and value < self.minimum) or (
                self.maximum is not None and value > self.maximum) or (
                self.one_of is not None and value not in self.one_of):
            raise tok.loc.error(f"{where}: {text} is out of range (expected {self.expected()})")
        return value


def _fmt(x: float) -> str:
    return f"{x:g}"


@dataclass(frozen=True)
class CommandSpec:
    """A command of the language.

    Attributes:
        name: the name without its colon, e.g. ``"stepheight"``.
        args: the argument schema. With ``repeat``, the schema of one group
            (e.g. ``x y θ`` of a step) that may repeat.
        help: one line for ``hwpg commands`` and the docs, or a function returning it
            (for a help that lists strategies registered later).
        default: default values (parameter commands), or None.
        apply: ``apply(state, values, loc)`` puts the values into the script
            state. Plain parameters store ``values`` under ``name``.
        repeat: the arguments are whole groups of ``args`` (at least one group).
        group_schema: for ``repeat`` commands whose group depends on the state
            (``:stepseq`` reads 3 or 5 numbers per step by walk mode).
        aliases: other names accepted for the same command.
        handlers: names of the strategies that read it (filled by ``handles``).
    """

    name: str
    args: tuple[Arg, ...]
    help: str | Callable[[], str]
    default: tuple | None = None
    apply: Callable[[Any, tuple, Location], None] | None = None
    repeat: bool = False
    group_schema: Callable[[Any], tuple[Arg, ...]] | None = None
    aliases: tuple[str, ...] = ()
    handlers: list[str] = field(default_factory=list)

    def help_text(self) -> str:
        return self.help() if callable(self.help) else self.help

    def signature(self) -> str:
        inner = " ".join(a.describe() for a in self.args)
        return f":{self.name} {inner} …" if self.repeat else f":{self.name} {inner}".rstrip()

    def default_text(self) -> str:
        if self.default is None:
            return "—"
        return " ".join(_fmt(v) if isinstance(v, float) else str(v) for v in self.default)


class UnknownCommand(KeyError):
    pass


class CommandRegistry:
    """Maps ``:names`` to their specs and to the strategies that handle them."""

    def __init__(self) -> None:
        self._specs: dict[str, CommandSpec] = {}
        self._alias: dict[str, str] = {}

    def register(self, spec: CommandSpec, handler: str) -> CommandSpec:
        """Add a command (or, if it exists with the same schema, a handler of it)."""
        existing = self._specs.get(spec.name)
        if existing is not None:
            if existing.args != spec.args:
                raise ValueError(f"command :{spec.name} registered twice with different arguments")
            self.handles(spec.name, handler)
            return existing
        self._specs[spec.name] = spec
        for alias in spec.aliases:
            self._alias[alias] = spec.name
        spec.handlers.append(handler)
        return spec

    def handles(self, name: str, handler: str) -> None:
        """Declare that ``handler`` also reads the value of ``:name``.

        The registering strategy stays first; the others are kept in alphabetical order, so that
        the listing (``hwpg commands``, docs/commands.md) does not depend on the import order.
        """
        spec = self.get(name)
        if handler not in spec.handlers:
            spec.handlers.append(handler)
            spec.handlers[1:] = sorted(spec.handlers[1:], key=str.lower)

    def get(self, name: str) -> CommandSpec:
        key = self._alias.get(name, name)
        try:
            return self._specs[key]
        except KeyError:
            raise UnknownCommand(name) from None

    def __contains__(self, name: str) -> bool:
        return name in self._specs or name in self._alias

    def names(self) -> list[str]:
        return sorted(self._specs, key=str.lower)

    def specs(self) -> list[CommandSpec]:
        return [self._specs[n] for n in self.names()]

    def suggest(self, name: str) -> list[str]:
        pool = list(self._specs) + list(self._alias)
        lower = {n.lower(): n for n in pool}
        if name.lower() in lower:
            return [lower[name.lower()]]
        return [lower[n] for n in difflib.get_close_matches(name.lower(), list(lower), n=3, cutoff=0.6)]

    def defaults(self) -> dict[str, Any]:
        """Initial parameter values: every command that has a default."""
        out: dict[str, Any] = {}
        for spec in self._specs.values():
            if spec.default is not None:
                out[spec.name] = spec.default[0] if len(spec.default) == 1 else tuple(spec.default)
        return out

    def markdown(self) -> str:
        """The command reference as Markdown (docs/commands.md is checked against it)."""
        lines = [
            "| command | arguments | default | handled by | what it does |",
            "| --- | --- | --- | --- | --- |",
        ]
        for s in self.specs():
            args = " ".join(f"`{a.describe()}`" for a in s.args) + (" …" if s.repeat else "")
            names = f"`:{s.name}`" + "".join(f" (`:{a}`)" for a in s.aliases)
            handlers = ", ".join(s.handlers)
            lines.append(f"| {names} | {args or '—'} | {s.default_text()} | {handlers} | {s.help_text()} |")
        return "\n".join(lines) + "\n"


#: the one registry of the program; strategies register into it when imported
REGISTRY = CommandRegistry()


def parameter(name: str, *args: Arg, help: str | Callable[[], str], default: tuple | None, handler: str,
              aliases: tuple[str, ...] = ()) -> CommandSpec:
    """Register a plain parameter command (stores its value(s) under ``name``)."""
    return REGISTRY.register(CommandSpec(name=name, args=args, help=help, default=default, aliases=aliases), handler)
