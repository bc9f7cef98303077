"""Hostile command scripts: whatever the bytes, a clean exit code, one line, nothing left behind.

A seeded hypothesis search mutates valid scripts (random tokens, truncations,
huge, NaN, inf and negative numbers, non-UTF-8 bytes) and runs each through
the real CLI entry point in-process (a subprocess per example would cost half
a second). Bounded: a fixed number of examples, no deadline.
"""

from __future__ import annotations

import contextlib
import io
import re

import pytest
from conftest import ROOT, run_hwpg
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hwpg_cli.cli.main import main

BASE = (ROOT / "commands" / "talos-listing1.txt").read_text()
TOKENS = [":stepseq", ":stepheight", ":omega", ":walkmode", ":arc", ":finish", ":supportfoot", ":lastsupport",
          ":samplingperiod", ":previewcontroltime", ":SetAlgoForZmpTrajectory", ":comheight", "nan", "inf", "-inf",
          "1e308", "-1e308", "0", "-0.0", "1e-300", "5", "2", "-1", "0.2", "0.17", "-0.17", "Kajita", "PBW", "#",
          ":", "::", "\t", "\n", "0x10", "1_000", "é", "\u00a0", "\x00"]

LOCATED = re.compile(r"^\S.*?:\d+:\d+: error: .+|^\S+: error: .+|^hwpg: error: .+")


def run_main(args: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            main(args)
        except SystemExit as exc:
            return int(exc.code or 0), err.getvalue()
    return 0, err.getvalue()


def mutate(data: st.DataObject) -> bytes:
    text = BASE
    lines = text.splitlines(keepends=True)
    op = data.draw(st.sampled_from(["insert", "replace", "truncate", "delete", "bytes", "numbers"]))
    if op == "truncate":
        return text.encode()[: data.draw(st.integers(0, len(text)))]
    if op == "bytes":
        raw = bytearray(text.encode())
        for _ in range(data.draw(st.integers(1, 4))):
            raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
        return bytes(raw)
    if op == "delete":
        del lines[data.draw(st.integers(0, len(lines) - 1))]
        return "".join(lines).encode()
    words = text.split(" ")
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(words) - 1))
        tok = data.draw(st.sampled_from(TOKENS)) if op != "numbers" else data.draw(
            st.sampled_from(["nan", "inf", "-1e9", "1e9", "-0.5", "123456789", "1e-9"]))
        if op == "insert":
            words.insert(i, tok)
        else:
            words[i] = tok
    return " ".join(words).encode("utf-8", errors="surrogatepass")


@settings(max_examples=120, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_mutated_scripts_fail_cleanly(tmp_path, data):
    script = tmp_path / "fuzz.txt"
    script.write_bytes(mutate(data))
    out = tmp_path / "fuzz.h5"
    out.write_bytes(b"the user's previous file")
    code, err = run_main(["plan", str(script), "-o", str(out), "-q"])
    assert code in (0, 2, 3), err
    assert "Traceback" not in err
    if code:
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        assert LOCATED.match(lines[0]), lines[0]
        if code == 2:
            assert re.match(rf"^{re.escape(str(script))}(:\d+:\d+)?: error: ", lines[0]), lines[0]
        assert out.read_bytes() == b"the user's previous file"
    else:
        assert out.read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fuzz.h5", "fuzz.txt"]


@pytest.mark.parametrize("content", [b"", b"   \n\t\n", b"# only a comment\n", b"\xff\xfe\x00:stepseq",
                                     b" " * (10 * 1024 * 1024), b"\x00" * 100])
def test_degenerate_files(tmp_path, content):
    script = tmp_path / "s.txt"
    script.write_bytes(content)
    code, err = run_main(["plan", str(script), "-o", str(tmp_path / "s.h5")])
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and err.startswith(f"{script}:")
    assert not (tmp_path / "s.h5").exists()


def test_nul_byte_in_a_comment_is_located(tmp_path):
    # found by the fuzz test: HDF5 cannot store such a script's text, and no editor writes one
    script = tmp_path / "s.txt"
    script.write_bytes(b":omega 0.0 # a\x00b\n:stepseq 0.0 -0.085 0.0 0.2 0.17 0.0 0.0 -0.17 0.0\n")
    code, err = run_main(["plan", str(script), "-o", str(tmp_path / "s.h5")])
    assert code == 2 and err.strip() == f"{script}:1:15: error: NUL byte (expected a text file)"


def test_directory_instead_of_a_script(tmp_path):
    r = run_hwpg("plan", tmp_path, "-o", tmp_path / "x.h5")
    assert r.returncode == 2 and "is a directory" in r.stderr
