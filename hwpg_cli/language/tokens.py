"""Splitting a command script into located tokens.

A script is UTF-8 text; ``#`` starts a comment to the end of the line; tokens
are separated by white space; a token starting with ``:`` names a command and
every token up to the next command is one of its arguments, so a command may
span lines.
"""

from __future__ import annotations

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


def decode_script(data: bytes, file: str) -> str:
    """Decode a script's bytes, locating the first byte that is not UTF-8 text."""
    nul = data.find(b"\0")
    if nul >= 0:
        before = data[:nul]
        raise ScriptError("NUL byte (expected a text file)", file=file, line=before.count(b"\n") + 1,
                          col=nul - (before.rfind(b"\n") + 1) + 1)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        line = before.count(b"\n") + 1
        col = exc.start - (before.rfind(b"\n") + 1) + 1
        raise ScriptError(f"not UTF-8 text (byte 0x{data[exc.start]:02x}) (expected a UTF-8 command script)",
                          file=file, line=line, col=col) from None


def tokenize(text: str, file: str) -> list[Token]:
    tokens: list[Token] = []
    # Lines end at \n only (str.splitlines would also split at form feeds and
    # U+2028, and the line numbers would no longer be an editor's).
    for lineno, line in enumerate(text.split("\n"), start=1):
        line = line.removesuffix("\r")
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
