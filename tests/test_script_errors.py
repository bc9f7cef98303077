"""Every error path of the command language, through the real CLI, as a shell script sees it.

Each case runs ``python -m hwpg_cli plan walk.txt -o out/walk.h5`` in a subprocess
from the repository root, with the script in a fresh temporary folder, and must:

- exit with code 2 (bad input), print nothing on stdout and exactly one line on
  stderr, with no Python traceback;
- locate the error as ``walk.txt:LINE:COL: error: …`` at the offending token
  (``--set:INDEX:COL`` for the INDEX-th ``--set``) and say what was expected;
- leave the output folder as it was: the output file that was already there
  byte for byte unchanged, no new file, no temporary file (``.hwpg-tmp-*``).
  Cases named ``…-fresh-output`` (one per stage where a run can fail: reading,
  parsing, ``--set``, cross-checks, step planning) start with an empty output
  folder instead and must leave it empty (their twin checks the message).

Script texts mark the offending position with ``»`` (removed before the script
is written); LINE:COL are computed from it, 1-based, in characters.

A subprocess costs about 0.4 s, so the runs of all the selected cases are
started together, a few at a time, the first time a test of this module needs
one; each test then checks its own run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TEMP_PREFIX = ".hwpg-tmp-"
MARK = "»"
#: what a user's earlier trajectory file holds; a failed run must not touch it
OLD_CONTENT = b"\x89HDF\r\n\x1a\n" + b"an earlier trajectory file that a failed run must keep\n" * 64
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
#: the shortest useful walk on Talos: the ZMP moves onto the right foot, the left foot swings once
VALID = ":stepseq 0.0 -0.085 0.0 0.0 0.17 0.0\n"


# -- running the CLI ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Run:
    code: int
    out: str
    err: str

    def shown(self) -> str:
        return f"exit {self.code}\nstdout: {self.out!r}\nstderr: {self.err!r}"


def run_plan(argv: list[str]) -> Run:
    env = {k: v for k, v in os.environ.items() if k != "HWPG_DEBUG"}
    p = subprocess.run([sys.executable, "-m", "hwpg_cli", "plan", *argv], cwd=ROOT, env=env,
                       stdin=subprocess.DEVNULL, capture_output=True, timeout=300)
    return Run(p.returncode, p.stdout.decode("utf-8", "replace"), p.stderr.decode("utf-8", "replace"))


@dataclass(frozen=True)
class CliCase:
    """A CLI call: ``setup(folder)`` prepares the case's folder and returns the argv after ``plan``."""

    id: str
    make: Callable[[Path], list[str]] | None = None

    def setup(self, folder: Path) -> list[str]:
        assert self.make is not None
        return self.make(folder)


@dataclass
class Ran:
    folder: Path
    run: Run


@pytest.fixture(scope="module")
def ran(request, tmp_path_factory) -> dict[str, Ran]:
    """Case id → its folder and finished run, for every selected case of this module, run concurrently."""
    cases: dict[str, CliCase] = {}
    for item in request.session.items:
        spec = getattr(item, "callspec", None)
        if item.module is request.module and spec is not None and isinstance(spec.params.get("c"), CliCase):
            cases[spec.params["c"].id] = spec.params["c"]
    folders = {k: tmp_path_factory.mktemp(k[:40]) for k in cases}
    argvs = [c.setup(folders[k]) for k, c in cases.items()]
    with ThreadPoolExecutor(max_workers=(os.cpu_count() or 2) + 1) as pool:
        runs = list(pool.map(run_plan, argvs))
    return {k: Ran(folders[k], r) for k, r in zip(cases, runs)}


def temp_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.name.startswith(TEMP_PREFIX))


def assert_one_line_error(r: Run) -> str:
    """Exit 2, silent stdout, exactly one stderr line, no traceback, says what was expected."""
    assert "Traceback" not in r.err, r.shown()
    assert r.code == 2, r.shown()
    assert r.out == "", r.shown()
    assert r.err.endswith("\n") and r.err.count("\n") == 1 and r.err.strip(), \
        f"expected exactly one line on stderr\n{r.shown()}"
    line = r.err.rstrip("\n")
    assert "error" in line, r.shown()
    assert "expected" in line.lower(), f"the message does not say what was expected\n{r.shown()}"
    return line


def assert_output_untouched(folder: Path, fresh: bool) -> None:
    out = folder / "out"
    if fresh:
        assert sorted(p.name for p in out.iterdir()) == [], "a failed run wrote into the output folder"
    else:
        assert sorted(p.name for p in out.iterdir()) == ["walk.h5"], "a failed run left a file beside the output"
        assert (out / "walk.h5").read_bytes() == OLD_CONTENT, "a failed run changed the existing output file"
    assert temp_files(folder) == [], "a temporary file was left behind"


def output_folder(folder: Path, fresh: bool) -> Path:
    out = folder / "out"
    out.mkdir()
    if not fresh:
        (out / "walk.h5").write_bytes(OLD_CONTENT)
    return out / "walk.h5"


# -- failing scripts ------------------------------------------------------------------------------

@dataclass(frozen=True)
class ScriptCase(CliCase):
    """A failing script.

    Attributes:
        text: the script, with ``»`` before the offending token (or bytes, located by ``at``).
        must: substrings of the message.
        at: (line, col) for byte scripts.
        also_col: another column accepted (when two tokens share the blame).
        sets: ``--set`` values.
        head: the expected start of the message, instead of ``walk.txt:LINE:COL: error: ``.
        fresh: the output folder starts empty (else it holds an earlier walk.h5).
    """

    text: str | bytes = ""
    must: tuple[str, ...] = ()
    at: tuple[int, int] | None = None
    also_col: int | None = None
    sets: tuple[str, ...] = ()
    head: str | None = None
    fresh: bool = False

    def script(self) -> tuple[bytes, int, int]:
        if isinstance(self.text, bytes):
            assert self.at is not None
            return self.text, *self.at
        if MARK not in self.text:  # --set cases: located by ``head``
            return self.text.encode("utf-8"), 0, 0
        i = self.text.index(MARK)
        before = self.text[:i]
        line = before.count("\n") + 1
        col = i - (before.rfind("\n") + 1) + 1
        return self.text.replace(MARK, "", 1).encode("utf-8"), line, col

    def setup(self, folder: Path) -> list[str]:
        script = folder / "walk.txt"
        script.write_bytes(self.script()[0])
        return [str(script), "-o", str(output_folder(folder, self.fresh)),
                *(a for s in self.sets for a in ("--set", s))]


def case(id: str, text: str | bytes, *must: str, **kw):
    return pytest.param(ScriptCase(id, text=text, must=must, **kw), id=id)


def setcase(id: str, sets: list[str], head: str, *must: str, **kw):
    return pytest.param(ScriptCase(id, text=VALID, must=must, sets=tuple(sets), head=head, **kw), id=id)


def fresh(p):
    """The same case, towards an empty output folder."""
    c = p.values[0]
    c2 = replace(c, id=c.id + "-fresh-output", fresh=True)
    return pytest.param(c2, id=c2.id)


NOT_ALTERNATING = (":stepseq 0.0 -0.085 0.0\n"
                   "         0.2  0.17 0.0\n"
                   "         0.2  »0.17 0.0\n"
                   "         0.0 -0.17 0.0\n")

SCRIPT_CASES = [
    # unknown commands, with the closest names
    case("unknown-command-suggests-closest", ":stepheight 0.07\n»:stepheigth 0.1\n" + VALID,
         "unknown command ':stepheigth'", "did you mean :stepheight"),
    case("unknown-command-wrong-case", "»:StepHeight 0.07\n" + VALID, "':StepHeight'", ":stepheight"),
    case("unknown-command-nothing-close", ":omega 0.0\n  »:jump 1.0\n" + VALID, "unknown command ':jump'",
         "hwpg commands"),
    # wrong number of arguments
    case("missing-argument", ":omega 0.0\n:stepheight»\n:omega 0.0\n" + VALID,
         ":stepheight takes 1 argument, got 0", ":stepheight h [m]"),
    case("extra-argument", ":stepheight 0.07 »0.08\n" + VALID, "takes 1 argument, got 2"),
    case("arc-three-of-four-arguments", ":supportfoot 1\n:arc 0.0 0.5 30»\n:finish\n", "takes 4 arguments, got 3"),
    case("argument-to-lastsupport", ":supportfoot 1\n:lastsupport »1\n:finish\n", "takes 0 arguments, got 1"),
    # not numbers, not finite, out of range
    case("not-a-number-line3-col14", "# header\n:omega 0.0\n:stepheight  »0.o7\n" + VALID,
         "'0.o7' is not a number", "expected a number"),
    case("decimal-comma", ":stepheight »0,07\n" + VALID, "'0,07' is not a number"),
    case("integer-expected", ":walkmode »0.5\n" + VALID, "is not an integer"),
    # jrl-walkgen's istream >> double reads no NaN or Infinity: they are not numbers
    case("nan", ":samplingperiod »NaN\n" + VALID, "'NaN' is not a number"),
    case("minus-infinity", ":comheight »-Infinity\n" + VALID, "'-Infinity' is not a number"),
    case("overflow", ":comheight »1e999\n" + VALID, "1e999 is not finite"),
    case("negative-period", ":samplingperiod »-0.005\n" + VALID, "out of range", "> 0"),
    case("negative-step-height", ":omega 0.0\n:stepheight »-0.01\n" + VALID, "out of range", "[0, 2]"),
    case("supportfoot-out-of-range", ":supportfoot »2\n:lastsupport\n:finish\n", "out of range"),
    # values that do not fit the sampling period
    case("preview-time-not-multiple-of-period", ":previewcontroltime »1.6031\n" + VALID,
         ":previewcontroltime 1.6031 is not a multiple of the sampling period 0.005"),
    case("single-support-not-multiple-of-period", ":omega 0.0\n:singlesupporttime »0.7812\n" + VALID,
         ":singlesupporttime 0.7812 is not a multiple"),
    case("double-support-not-multiple-of-period", ":doublesupporttime »0.0123\n" + VALID,
         ":doublesupporttime 0.0123 is not a multiple"),
    # a new period that the *default* preview time (1.6 s) is not a multiple of: locate the period
    case("default-preview-time-not-multiple-of-new-period", ":samplingperiod »0.007\n" + VALID,
         "not a multiple", also_col=1),
    case("single-support-too-short-for-period",
         ":samplingperiod 0.1\n:previewcontroltime 1.6\n:doublesupporttime 0.1\n:singlesupporttime »0.2\n" + VALID,
         ":singlesupporttime 0.2"),
    # :stepseq groups
    case("stepseq-count-not-multiple-of-3", ":stepseq 0.0 -0.085 0.0 »0.0 0.17\n",
         "5 arguments", "groups of 3"),
    case("stepseq-without-arguments", ":stepseq»\n", "0 arguments", "groups of 3"),
    case("stepseq-count-not-multiple-of-5-in-walkmode-5",
         ":walkmode 5\n:stepseq 0.0 -0.085 0.0 0.78 0.02 »0.0 0.17 0.0\n", "8 arguments", "groups of 5"),
    case("stepseq-triplets-in-walkmode-5", ":walkmode 5\n:stepseq 0.0 -0.085 0.0 0.0 0.17 »0.0\n",
         "6 arguments", "groups of 5", "tss tds"),
    case("stepseq-tss-not-multiple-in-walkmode-5",
         ":walkmode 5\n:stepseq 0.0 -0.085 0.0 0.78 0.02\n         0.0  0.17 0.0 »0.7812 0.02\n",
         "0.7812 is not a multiple"),
    # tokens before the first command
    case("number-before-first-command", "  »0.07 :stepheight 0.07\n" + VALID, "unexpected '0.07'",
         "expected a command"),
    case("command-without-colon", "# header\n»stepheight 0.07\n" + VALID, "unexpected 'stepheight'"),
    # names from a fixed list
    case("unknown-zmp-algorithm", ":SetAlgoForZmpTrajectory »Wieber\n" + VALID, "unknown value 'Wieber'",
         "Kajita", "KajitaOneStage"),
    case("zmp-algorithm-wrong-case", ":SetAlgoForZmpTrajectory »kajita\n" + VALID, "did you mean Kajita"),
    case("walkmode-2-needs-an-obstacle", ":walkmode »2\n" + VALID, ":walkmode 2", "needs :obstacleparameters"),
    case("walkmode-3-not-available", ":walkmode »3\n" + VALID, ":walkmode 3", "not available", "0", "2", "5"),
    case("bad-zmp-frame", ":SetZMPFrame »foot\n" + VALID, "unknown value 'foot'", "world", "waist"),
    # encoding, empty scripts
    case("non-utf8-byte", b":stepheight 0.07\n:omega 0.0 \xff\n" + VALID.encode(), "UTF-8", "0xff", at=(2, 12)),
    case("latin1-byte-in-comment", b"# caf\xe9 au lait\n" + VALID.encode(), "UTF-8", "0xe9", at=(1, 6)),
    case("empty-file", b"", "empty", at=(1, 1)),
    case("comment-only-file", "»# a header and no command\n   # an indented comment\n\n", "empty"),
    # the walk
    case("walk-never-finished", "»:supportfoot 1\n:lastsupport\n", "never finished", ":finish"),
    case("finish-without-walk", ":stepheight 0.07\n»:finish\n", ":finish with no step"),
    case("no-walk", "»:stepheight 0.07\n", "plans no walk"),
    case("two-walks", VALID + "»" + VALID, "one walk per script"),
    case("supportfoot-walk-after-stepseq", VALID + "»:supportfoot 1\n:lastsupport\n:finish\n",
         "one walk per script"),
    case("arc-before-support-foot", "»:arc 0.0 0.5 30 1\n:finish\n", ":arc before any support foot"),
    case("walk-without-swing", "»:supportfoot 1\n:finish\n", "no swing"),
    case("supportfoot-zero", ":supportfoot »0\n:lastsupport\n:finish\n", "0 is out of range (expected -1 or 1)"),
    case("first-step-y-zero", ":stepseq 0.0 »0.0 0.0 0.0 0.17 0.0\n", "y = 0"),
    case("steps-do-not-alternate-line3", NOT_ALTERNATING, "alternate"),
    # layout: commands over several lines, comments, line endings
    case("error-on-second-line-of-command",
         ":stepseq 0.0 -0.085 0.0\n         0.2 0.17 »x\n         0.0 -0.17 0.0\n", "'x' is not a number", "theta"),
    case("comment-line-inside-command",
         ":stepseq 0.0 -0.085 0.0   # first support\n  # a whole comment line\n  0.2 0.17 »y  # bad theta\n",
         "'y' is not a number"),
    case("comments-mid-line", ":stepheight 0.07 # a comment :with 1 2 3\n:omega 0.0 # x\n:stepheight »oops # c\n"
         + VALID, "'oops' is not a number"),
    case("comment-without-space", ":stepheight 0.07# :omega 1 2\n:omega »abc\n" + VALID, "'abc' is not a number"),
    case("comment-hides-argument", ":stepheight» # 0.07\n" + VALID, "takes 1 argument, got 0"),
    case("crlf-line-endings", ":stepheight 0.07\r\n:stepheight »abc\r\n" + VALID, "'abc' is not a number"),
    case("tab-separated-no-final-newline", VALID + ":stepheight\t»abc", "'abc' is not a number"),
    case("form-feed-in-comment", "# section one\f\n:stepheight »abc\n" + VALID, "'abc' is not a number"),
    case("unicode-line-separator-in-comment", "# walk\u2028forward\n:stepheight »abc\n" + VALID,
         "'abc' is not a number"),
]

SET_CASES = [
    setcase("set-unknown-name-suggests", ["stepheigth=0.05"], "--set:1:1: error: ",
            "unknown parameter 'stepheigth'", "did you mean stepheight"),
    setcase("set-not-a-number", ["stepheight=abc"], "--set:1:12: error: ", "'abc' is not a number"),
    setcase("set-out-of-range", ["stepheight=-0.01"], "--set:1:12: error: ", "out of range", "[0, 2]"),
    setcase("set-nan", ["samplingperiod=nan"], "--set:1:16: error: ", "'nan' is not a number"),
    setcase("set-stepseq-not-a-parameter", ["stepseq=0,0.1,0"], "--set:1:1: error: ", ":stepseq is not a parameter"),
    setcase("set-missing-equals", ["stepheight"], "--set:1:1: error: ", "name=value"),
    setcase("set-empty-name", ["=0.05"], "--set:1:1: error: ", "unknown parameter"),
    setcase("set-empty-value", ["stepheight="], "--set:1:12: error: ", "takes 1 argument, got 0"),
    setcase("set-second-option-bad", ["stepheight=0.05", "omega=x"], "--set:2:7: error: ", "'x' is not a number"),
    setcase("set-two-values", ["singlesupporttime=0.7,0.8"], "--set:1:23: error: ", "takes 1 argument, got 2"),
    setcase("set-not-multiple-of-period", ["previewcontroltime=1.6031"], "--set:1:20: error: ", "is not a multiple"),
    setcase("set-walkmode-2", ["walkmode=2"], "--set:1:10: error: ", "needs :obstacleparameters"),
    setcase("set-walkmode-7", ["walkmode=7"], "--set:1:10: error: ", "not available"),
    setcase("set-unknown-algorithm", ["SetAlgoForZmpTrajectory=Foo"], "--set:1:25: error: ", "Kajita",
            "KajitaOneStage"),
]

_BY_ID = {p.id: p for p in SCRIPT_CASES + SET_CASES}
#: one case per stage where a run can fail, again towards an empty output folder
FRESH_CASES = [fresh(_BY_ID[k]) for k in (
    "non-utf8-byte",                   # reading the script
    "not-a-number-line3-col14",        # parsing
    "two-walks",                       # applying commands
    "set-not-a-number",                # --set
    "set-not-multiple-of-period",      # cross-checks of the parameters
    "walk-without-swing",              # step planning, after the robot is loaded
)]


@pytest.mark.parametrize("c", SCRIPT_CASES + SET_CASES + FRESH_CASES)
def test_script_error(ran: dict[str, Ran], c: ScriptCase) -> None:
    r = ran[c.id]
    msg = assert_one_line_error(r.run)
    assert_output_untouched(r.folder, c.fresh)
    if c.fresh:
        return  # its twin checks the message; this one is about the empty output folder
    if c.head is not None:
        heads = [c.head]
    else:
        _, line, col = c.script()
        cols = [col] if c.also_col is None else sorted({col, c.also_col})
        heads = [f"{r.folder / 'walk.txt'}:{line}:{k}: error: " for k in cols]
    assert any(msg.startswith(h) for h in heads), \
        f"expected the message to start with {' or '.join(map(repr, heads))}\nCLI printed: {msg!r}"
    for s in c.must:
        assert s in msg, f"{s!r} missing from: {msg!r}"


# -- the script file itself ------------------------------------------------------------------------

def _missing_script(folder: Path) -> list[str]:
    return [str(folder / "walk.txt"), "-o", str(output_folder(folder, fresh=False))]


def _script_is_directory(folder: Path) -> list[str]:
    (folder / "walk.txt").mkdir()
    return [str(folder / "walk.txt"), "-o", str(output_folder(folder, fresh=False))]


@pytest.mark.parametrize(("c", "must"), [
    pytest.param(CliCase("missing-script", _missing_script), "no such file", id="missing-script"),
    pytest.param(CliCase("script-is-a-directory", _script_is_directory), "is a directory",
                 id="script-is-a-directory"),
])
def test_script_file_error(ran: dict[str, Ran], c: CliCase, must: str) -> None:
    r = ran[c.id]
    msg = assert_one_line_error(r.run)
    assert msg.startswith(f"{r.folder / 'walk.txt'}:"), f"the message does not start with the script: {msg!r}"
    assert must in msg, msg
    assert_output_untouched(r.folder, fresh=False)


# -- the output path -------------------------------------------------------------------------------

def _with_script(make_output: Callable[[Path], str]) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        (folder / "walk.txt").write_text(VALID, encoding="utf-8")
        return [str(folder / "walk.txt"), "-o", make_output(folder)]
    return setup


def _parent_is_file(folder: Path) -> str:
    (folder / "notes.txt").write_text("not a folder\n")
    return str(folder / "notes.txt" / "walk.h5")


def _target_is_directory(folder: Path) -> str:
    (folder / "out" / "walk.h5").mkdir(parents=True)
    return str(folder / "out")


OUTPUT_CASES = [
    # (a missing output folder is created: tests/test_output_folders.py)
    pytest.param(CliCase("output-parent-is-a-file", _with_script(_parent_is_file)), id="output-parent-is-a-file"),
    # -o out with one script writes out/walk.h5; here that path is itself a directory
    pytest.param(CliCase("output-file-is-a-directory", _with_script(_target_is_directory)),
                 id="output-file-is-a-directory"),
    # (-o DIR with an existing DIR is not an error: the plan goes into DIR, like cp;
    # tests/test_robustness.py checks it)
]


@pytest.mark.parametrize("c", OUTPUT_CASES)
def test_output_path_error(ran: dict[str, Ran], c: CliCase) -> None:
    r = ran[c.id]
    assert_one_line_error(r.run)
    f = r.folder
    files = sorted(str(p.relative_to(f)) for p in f.rglob("*"))
    expected = {
        "output-parent-is-a-file": ["notes.txt", "walk.txt"],
        "output-file-is-a-directory": ["out", "out/walk.h5", "walk.txt"],
    }[c.id]
    assert files == expected, f"a failed run changed the folder: {files}"
    if c.id == "output-parent-is-a-file":
        assert (f / "notes.txt").read_text() == "not a folder\n"


# -- controls: valid scripts plan ------------------------------------------------------------------

LEXICAL = (
    "# Every lexical feature at once: comments, '#' mid-line, a command over lines,\r\n"
    "# CRLF endings, tabs, blank lines.\r\n"
    "\r\n"
    ":omega 0.0   # toe/heel pitch\r\n"
    ":stepheight\t0.07# no space before the comment\r\n"
    "\r\n"
    ":stepseq 0.0 -0.085 0.0   # ZMP onto the right foot\r\n"
    "   # a whole comment line inside the command\r\n"
    "         0.1  0.17 0.0\r\n"
    "         0.0 -0.17 0.0"
)


def _valid(fresh_output: bool) -> Callable[[Path], list[str]]:
    def setup(folder: Path) -> list[str]:
        (folder / "walk.txt").write_text(VALID, encoding="utf-8")
        return [str(folder / "walk.txt"), "-o", str(output_folder(folder, fresh_output))]
    return setup


def _lexical(folder: Path) -> list[str]:
    (folder / "walk.txt").write_bytes(LEXICAL.encode("utf-8"))
    return [str(folder / "walk.txt"), "-o", str(output_folder(folder, True)), "-q",
            "--set", "stepheight=0.05", "--set", "singlesupporttime=0.9"]


@pytest.mark.parametrize("c", [
    pytest.param(CliCase("valid-shortest-script", _valid(True)), id="valid-shortest-script"),
    pytest.param(CliCase("valid-over-existing-output", _valid(False)), id="valid-over-existing-output"),
    pytest.param(CliCase("valid-lexical-features-and-set", _lexical), id="valid-lexical-features-and-set"),
])
def test_valid_script_plans(ran: dict[str, Ran], c: CliCase) -> None:
    """Controls: a valid script exits 0 and writes its HDF5 file, replacing an earlier one."""
    r = ran[c.id]
    assert r.run.code == 0 and r.run.err == "", r.run.shown()
    out = r.folder / "out"
    assert sorted(p.name for p in out.iterdir()) == ["walk.h5"]
    assert (out / "walk.h5").read_bytes()[:8] == HDF5_SIGNATURE
    assert temp_files(r.folder) == []
    if c.id == "valid-lexical-features-and-set":
        import h5py

        assert r.run.out == "", "-q printed something"
        with h5py.File(out / "walk.h5", "r") as h:
            params = json.loads(h.attrs["parameters"])
        assert params["stepheight"] == pytest.approx(0.05)
        assert params["singlesupporttime"] == pytest.approx(0.9)
    else:
        # the summary line, then the validation's verdict (every check passes on this walk)
        lines = r.run.out.splitlines()
        verdict = ["validation: PASS: 8 of 8 checks passed"]
        assert lines[0].startswith(f"{out / 'walk.h5'}: ") and lines[1:] == verdict, r.run.shown()
