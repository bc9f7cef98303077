"""Splitting a command script into located tokens, and reading its numbers.

A script is UTF-8 text (a leading byte order mark is skipped); lines end with
LF, CR LF or a lone CR; ``#`` starts a comment to the end of the line; tokens
are separated by white space; a token starting with ``:`` names a command and
every token up to the next command is one of its arguments, so a command may
span lines.

Numbers are read as jrl-walkgen's ``istream >> double`` reads them: ASCII
digits, an optional sign, decimal point and exponent (``-0.5``, ``.5``, ``2.``,
``1e-3``). Python's ``float`` would also take ``1_0``, ``inf``, ``nan`` and
non-ASCII digits (fullwidth, Arabic-Indic); the language does not.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from hwpg_cli.errors import ScriptError


@dataclass(frozen=True)
class Location:
    """Where something was written: file name, 1-based line and column."""

    file: str
    line: int
    col: int

    def error(self, message: str) -> ScriptError:
        return ScriptError(message, file=self.file, line=self.line, col=self.col)


@dataclass(frozen=True)
class Token:
    text: str
    loc: Location


@dataclass(frozen=True)
class RawCommand:
    """A command name and its argument tokens, as written."""

    name: str
    loc: Location
    args: tuple[Token, ...]
    end: Location  # just after the last token: where a missing argument was expected


BOM = b"\xef\xbb\xbf"
#: the line ends an editor knows (str.splitlines would also split at form feeds and
#: U+2028, and the line numbers would no longer be an editor's)
_LINE_END = re.compile(r"\r\n|\r|\n")
_LINE_END_BYTES = re.compile(rb"\r\n|\r|\n")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_INTEGER = re.compile(r"[+-]?[0-9]+")


def read_number(text: str, integer: bool = False) -> float | int | None:
    """The value of a number token as jrl-walkgen reads it, or None if it is not one (see the module)."""
    if integer:
        return int(text) if _INTEGER.fullmatch(text) else None
    return float(text) if _NUMBER.fullmatch(text) else None


def _located(data: bytes, offset: int) -> tuple[int, int]:
    """1-based (line, column) of a byte offset, with every line-end convention."""
    ends = [m.end() for m in _LINE_END_BYTES.finditer(data, 0, offset)]
    return len(ends) + 1, offset - (ends[-1] if ends else 0) + 1


def decode_script(data: bytes, file: str) -> str:
    """Decode a script's bytes (a leading BOM dropped), locating the first byte that is not UTF-8 text."""
    data = data.removeprefix(BOM)
    nul = data.find(b"\0")
    if nul >= 0:
        line, col = _located(data, nul)
        raise ScriptError("NUL byte (expected a text file)", file=file, line=line, col=col)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line, col = _located(data, exc.start)
        raise ScriptError(f"not UTF-8 text (byte 0x{data[exc.start]:02x}) (expected a UTF-8 command script)",
                          file=file, line=line, col=col) from None


def tokenize(text: str, file: str) -> list[Token]:
    tokens: list[Token] = []
    for lineno, line in enumerate(_LINE_END.split(text.removeprefix("\ufeff")), start=1):
        code = line.split("#", 1)[0]
        col = 0
        n = len(code)
        while col < n:
            if code[col].isspace():
                col += 1
                continue
            start = col
            while col < n and not code[col].isspace():
                col += 1
            tokens.append(Token(code[start:col], Location(file, lineno, start + 1)))
    return tokens


def group_commands(tokens: list[Token], file: str) -> list[RawCommand]:
    """Group tokens into commands; anything before the first ``:name`` is an error."""
    commands: list[RawCommand] = []
    i = 0
    while i < len(tokens):
        tok = tokens[i]
        if not tok.text.startswith(":") or len(tok.text) == 1:
            raise tok.loc.error(f"unexpected {tok.text!r} (expected a command such as ':stepheight 0.07')")
        j = i + 1
        while j < len(tokens) and not (tokens[j].text.startswith(":") and len(tokens[j].text) > 1):
            j += 1
        args = tuple(tokens[i + 1 : j])
        last = args[-1] if args else tok
        end = Location(file, last.loc.line, last.loc.col + len(last.text))
        commands.append(RawCommand(tok.text[1:], tok.loc, args, end))
        i = j
    return commands
