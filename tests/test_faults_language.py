"""The command language reads numbers, byte order marks and line ends as jrl-walkgen does."""

from __future__ import annotations

import pytest

from hwpg_cli.errors import ScriptError
from hwpg_cli.language.parser import parse_text
from hwpg_cli.language.tokens import decode_script, read_number, tokenize
from hwpg_cli.plugins import load_plugins

load_plugins()  # the commands of the language

WALK = ":stepheight 0.05\n# a comment\n:stepseq 0.0 -0.085 0.0\n 0.2 0.17 0.0\n 0.0 -0.17 0.0\n"


@pytest.mark.parametrize("text, value", [("0.5", 0.5), ("-0.5", -0.5), ("+2", 2.0), (".5", 0.5), ("2.", 2.0),
                                         ("1e-3", 1e-3), ("1E+3", 1e3), ("-0.0", -0.0), ("007", 7.0)])
def test_decimal_and_exponent_forms_are_numbers(text, value):
    assert read_number(text) == value


# C++'s istream >> double stops at the first character that is not part of an ASCII
# decimal number; Python's float() would take all of these.
@pytest.mark.parametrize("text", ["0.0_7", "1_0", "inf", "-inf", "nan", "NaN", "Infinity", "0x10", "1e", ".", "",
                                  "\uff10.\uff10\uff17", "\u0660.\u0660\u0667", "\u0967", "1,5", " 1", "1 ", "e3",
                                  "--1", "1.2.3"])
def test_other_forms_are_not_numbers(text):
    assert read_number(text) is None


@pytest.mark.parametrize("text, value", [("10", 10), ("-3", -3), ("+0", 0)])
def test_integers(text, value):
    assert read_number(text, integer=True) == value


@pytest.mark.parametrize("text", ["1_0", "1.0", "1e1", "\uff11", "0x1"])
def test_not_integers(text):
    assert read_number(text, integer=True) is None


@pytest.mark.parametrize("end", ["\n", "\r\n", "\r"])
def test_every_line_end_gives_the_same_commands_and_lines(end):
    text = WALK.replace("\n", end)
    reference = parse_text(WALK, "walk.txt")
    state = parse_text(text, "walk.txt")
    assert state.values == reference.values
    assert [s.values for s in state.steps] == [s.values for s in reference.steps]
    assert [(t.text, t.loc.line, t.loc.col) for t in tokenize(text, "w")] == \
        [(t.text, t.loc.line, t.loc.col) for t in tokenize(WALK, "w")]


def test_a_byte_order_mark_is_skipped_and_columns_stay_an_editors():
    data = b"\xef\xbb\xbf" + WALK.encode()
    text = decode_script(data, "walk.txt")
    assert [(t.text, t.loc.line, t.loc.col) for t in tokenize(text, "w")][:2] == [(":stepheight", 1, 1),
                                                                                  ("0.05", 1, 13)]


def test_errors_after_a_lone_cr_are_located_on_their_line():
    with pytest.raises(ScriptError) as e:
        parse_text(":stepheight 0.05\r# comment\r:stepheight 0.0_7\r", "walk.txt")
    assert (e.value.line, e.value.col) == (3, 13)
    with pytest.raises(ScriptError) as e:
        decode_script(b":omega 0\r:stepheight \xff\r", "walk.txt")
    assert (e.value.line, e.value.col) == (2, 13)
