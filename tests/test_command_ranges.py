"""Every documented range edge of every command, fed to the parser.

For each argument of each command in the registry (what ``hwpg commands`` and
docs/commands.md show), the values on its documented edges parse and the
values just beyond them are refused, with the documented range in the error.
The keyword commands of the PBW QP are checked against their help the same way.
"""

from __future__ import annotations

import pytest

from hwpg_cli.com.pbw.commands import CONSTRAINT_KEYS, PARAMETER_KEYS
from hwpg_cli.errors import ScriptError
from hwpg_cli.language.parser import parse_text
from hwpg_cli.language.registry import REGISTRY, Arg, CommandSpec
from hwpg_cli.plugins import load_plugins

load_plugins()
SPECS = [s for s in REGISTRY.specs() if s.args and not s.repeat]


def _valid(arg: Arg, default) -> str:
    if arg.kind is str:
        choices = arg.choices() if callable(arg.choices) else arg.choices
        return str(default) if default is not None else (choices[0] if choices else "word")
    if arg.one_of is not None:
        return str(arg.one_of[0])
    if default is not None:
        return repr(default) if arg.kind is float else str(default)
    if arg.minimum is not None:
        return str(arg.minimum + (1 if arg.positive else 0))
    return str(arg.maximum if arg.maximum is not None else 1)


def _line(spec: CommandSpec, index: int, value: str) -> str:
    defaults = list(spec.default or ()) + [None] * len(spec.args)
    values = [_valid(a, d) for a, d in zip(spec.args, defaults)]
    values[index] = value
    return f":{spec.name} {' '.join(values)}\n"


def _edges(arg: Arg) -> tuple[list[str], list[str]]:
    """(values on the documented edges, values just beyond them) of a numeric argument."""
    step = 1 if arg.kind is int else 1e-6
    inside, outside = [], []
    if arg.one_of is not None:
        inside += [str(v) for v in arg.one_of]
        outside += [str(v) for v in range(min(arg.one_of) - 1, max(arg.one_of) + 2) if v not in arg.one_of]
    if arg.minimum is not None:
        inside.append(repr(arg.kind(arg.minimum) + (step if arg.positive else 0)))
        outside.append(repr(arg.kind(arg.minimum) - step))
    if arg.positive:
        inside.append(repr(arg.kind(step)))
        outside.append("0")
    if arg.maximum is not None:
        inside.append(repr(arg.kind(arg.maximum)))
        outside.append(repr(arg.kind(arg.maximum) + step))
    if arg.kind is int:
        outside.append("0.5")
    return inside, outside


CASES = [(s, i) for s in SPECS for i, a in enumerate(s.args) if a.kind is not str]


@pytest.mark.parametrize("spec, index", CASES, ids=[f"{s.name}-{s.args[i].name}" for s, i in CASES])
def test_numeric_range_edges(spec, index):
    arg = spec.args[index]
    inside, outside = _edges(arg)
    for value in inside:
        parse_text(_line(spec, index, value), "t.txt")
    for value in outside:
        with pytest.raises(ScriptError) as err:
            parse_text(_line(spec, index, value), "t.txt")
        message = str(err.value)
        assert message.startswith("t.txt:1:") and f":{spec.name} {arg.name}" in message, message
        assert arg.expected() in message or "is not an integer" in message, message


WORDS = [(s, i) for s in SPECS for i, a in enumerate(s.args) if a.kind is str and a.choices is not None]


@pytest.mark.parametrize("spec, index", WORDS, ids=[f"{s.name}-{s.args[i].name}" for s, i in WORDS])
def test_every_documented_word_and_no_other(spec, index):
    arg = spec.args[index]
    choices = arg.choices() if callable(arg.choices) else arg.choices
    for word in choices:
        parse_text(_line(spec, index, word), "t.txt")
    with pytest.raises(ScriptError, match="unknown value"):
        parse_text(_line(spec, index, "nosuchword"), "t.txt")


@pytest.mark.parametrize("key, inside, outside", [
    ("XY", ["0 0", "0.07 0.05"], ["-1e-6 0", "0 -1e-6"]),
    ("T", ["1e-6", "0.01"], ["0", "-0.01"]),
    ("N", ["1", "2000"], ["0", "1.5", "2001"]),  # 2000: MAX_N, in the help
])
def test_pbw_constraint_keywords(key, inside, outside):
    for value in inside:
        parse_text(f":setpbwconstraint {key} {value}\n", "t.txt")
    for value in outside:
        with pytest.raises(ScriptError, match=f":setpbwconstraint {key}"):
            parse_text(f":setpbwconstraint {key} {value}\n", "t.txt")


PBW_KEYS = [(cmd, key, j) for cmd, keys in (("setpbwconstraint", CONSTRAINT_KEYS), ("setpbwparameters", PARAMETER_KEYS))
            for key, schema in keys.items() for j, a in enumerate(schema) if a.kind is not str]


@pytest.mark.parametrize("cmd, key, j", PBW_KEYS, ids=[f"{c}-{k}-{j}" for c, k, j in PBW_KEYS])
def test_pbw_keyword_range_edges(cmd, key, j):
    """Each numeric value of a PBW keyword, on and just beyond the edges of its schema (what the errors say)."""
    schema = (CONSTRAINT_KEYS if cmd == "setpbwconstraint" else PARAMETER_KEYS)[key]
    arg = schema[j]
    inside, outside = _edges(arg)
    fine = ["1" if a.kind is int else "0.01" for a in schema]
    for value, ok in [(v, True) for v in inside] + [(v, False) for v in outside]:
        words = [*fine[:j], value, *fine[j + 1:]]
        line = f":{cmd} {key} {' '.join(words)}\n"
        if ok:
            parse_text(line, "t.txt")
            continue
        with pytest.raises(ScriptError) as err:
            parse_text(line, "t.txt")
        assert f":{cmd} {key}: " in str(err.value) and (arg.expected() in str(err.value)
                                                         or "is not an integer" in str(err.value)), str(err.value)


def test_pbw_weights_are_non_negative():
    parse_text(":setpbwparameters WEIGHTS 0 0\n", "t.txt")
    for value in ("-1e-6 1", "1 -1e-6"):
        with pytest.raises(ScriptError, match="WEIGHTS"):
            parse_text(f":setpbwparameters WEIGHTS {value}\n", "t.txt")


def test_arc_foot_is_the_free_foot():
    """:arc's foot is the foot placed first: after :supportfoot 1 (left supports) it is -1."""
    from hwpg_cli.steps.step_stack import relative_steps

    state = parse_text(":supportfoot 1\n:arc 0.0 0.75 30.0 -1\n:lastsupport\n:finish\n", "t.txt")
    assert len(relative_steps(state, 0.085)) == 5
    state = parse_text(":supportfoot 1\n:arc 0.0 0.75 30.0 1\n:lastsupport\n:finish\n", "t.txt")
    with pytest.raises(ScriptError, match="the free foot"):
        relative_steps(state, 0.085)
    state = parse_text(":supportfoot 1\n:arc 0.0 0.05 30.0 -1\n:lastsupport\n:finish\n", "t.txt")
    with pytest.raises(ScriptError, match=":stepseq"):  # turning on the spot: points at :stepseq
        relative_steps(state, 0.085)
