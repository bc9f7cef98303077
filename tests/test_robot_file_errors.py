"""Every error path of robot files (``--robot NAME|path.toml``), through the real CLI.

Each case runs ``python -m hwpg_cli plan walk.txt --robot R -o out/walk.h5`` in a
subprocess from the repository root, with a valid script, and a robot file made
from a copy of a built-in one (``robots/talos.toml``, ``robots/hrp2-lipm.toml``)
with one thing broken. It must:

- exit with code 2, print nothing on stdout and exactly one line on stderr,
  with no Python traceback;
- name the robot file (or the unknown robot name) and the key at fault, say
  what was expected and, for a joint, frame or pose the model does not have,
  list the valid ones;
- leave the output folder as it was (an earlier walk.h5 byte for byte, no new
  file, no ``.hwpg-tmp-*`` file); the ``…-fresh-output`` cases start with an
  empty output folder and must leave it empty.

The runs of all selected cases are started together, a few at a time, the
first time a test of this module needs one (a subprocess costs about 0.5 s).
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TEMP_PREFIX = ".hwpg-tmp-"
OLD_CONTENT = b"\x89HDF\r\n\x1a\n" + b"an earlier trajectory file that a failed run must keep\n" * 64
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
#: the shortest useful walk: the ZMP moves onto the right foot, the left foot swings once
VALID = ":stepseq 0.0 -0.085 0.0 0.0 0.17 0.0\n"
TALOS = (ROOT / "robots" / "talos.toml").read_text(encoding="utf-8")
HRP2 = (ROOT / "robots" / "hrp2-lipm.toml").read_text(encoding="utf-8")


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


def edit(text: str, old: str, new: str) -> str:
    """``text`` with ``old`` replaced once; fails loudly if the built-in file no longer has ``old``."""
    assert old in text, f"the built-in robot file no longer contains {old!r}: update this test"
    return text.replace(old, new, 1)


def drop_table(text: str, header: str) -> str:
    """``text`` without the TOML table that starts at ``header`` (up to the next table or the end)."""
    start = text.index(header)
    nxt = text.find("\n[", start + len(header))
    return text[:start] + (text[nxt + 1:] if nxt >= 0 else "")


@dataclass(frozen=True)
class RobotCase:
    """A robot that must be refused.

    Attributes:
        id: test id.
        robot: the robot file's content (str or bytes), or a callable ``folder → --robot value``.
        must: substrings of the message (the key at fault, the valid names …).
        fresh: the output folder starts empty (else it holds an earlier walk.h5).
        names_file: the message must name the robot file's path.
    """

    id: str
    robot: str | bytes | Callable[[Path], str]
    must: tuple[str, ...] = ()
    fresh: bool = False
    names_file: bool = True

    def setup(self, folder: Path) -> list[str]:
        (folder / "walk.txt").write_text(VALID, encoding="utf-8")
        out = folder / "out"
        out.mkdir()
        if not self.fresh:
            (out / "walk.h5").write_bytes(OLD_CONTENT)
        if callable(self.robot):
            robot = self.robot(folder)
        else:
            path = folder / "robot.toml"
            path.write_bytes(self.robot if isinstance(self.robot, bytes) else self.robot.encode("utf-8"))
            robot = str(path)
        return [str(folder / "walk.txt"), "--robot", robot, "-o", str(out / "walk.h5")]

    def robot_path(self, folder: Path) -> str:
        return self.robot(folder) if callable(self.robot) else str(folder / "robot.toml")


@dataclass(frozen=True)
class ValidRobot:
    """A control: a copy of a built-in robot file plans."""

    id: str
    text: str

    def setup(self, folder: Path) -> list[str]:
        (folder / "walk.txt").write_text(VALID, encoding="utf-8")
        (folder / "robot.toml").write_text(self.text, encoding="utf-8")
        (folder / "out").mkdir()
        return [str(folder / "walk.txt"), "--robot", str(folder / "robot.toml"), "-o", str(folder / "out" / "walk.h5")]


@dataclass
class Ran:
    folder: Path
    run: Run


@pytest.fixture(scope="module")
def ran(request, tmp_path_factory) -> dict[str, Ran]:
    """Case id → its folder and finished run, for every selected case of this module, run concurrently."""
    cases = {}
    for item in request.session.items:
        spec = getattr(item, "callspec", None)
        if item.module is request.module and spec is not None and isinstance(spec.params.get("c"),
                                                                                (RobotCase, ValidRobot)):
            cases[spec.params["c"].id] = spec.params["c"]
    folders = {k: tmp_path_factory.mktemp(k[:40]) for k in cases}
    argvs = [c.setup(folders[k]) for k, c in cases.items()]
    with ThreadPoolExecutor(max_workers=(os.cpu_count() or 2) + 1) as pool:
        runs = list(pool.map(run_plan, argvs))
    return {k: Ran(folders[k], r) for k, r in zip(cases, runs)}


def temp_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.name.startswith(TEMP_PREFIX))


def assert_one_line_error(r: Run) -> str:
    assert "Traceback" not in r.err, r.shown()
    assert r.code == 2, r.shown()
    assert r.out == "", r.shown()
    assert r.err.endswith("\n") and r.err.count("\n") == 1 and r.err.strip(), \
        f"expected exactly one line on stderr\n{r.shown()}"
    line = r.err.rstrip("\n")
    assert "error" in line, r.shown()
    assert "expected" in line.lower(), f"the message does not say what was expected\n{r.shown()}"
    return line


# -- the cases --------------------------------------------------------------------------------------

def _missing(folder: Path) -> str:
    return str(folder / "nope.toml")


def _directory(folder: Path) -> str:
    (folder / "robots.toml").mkdir(exist_ok=True)
    return str(folder / "robots.toml")


TALOS_LEG = ('joints = ["leg_left_1_joint", "leg_left_2_joint", "leg_left_3_joint",\n'
             '          "leg_left_4_joint", "leg_left_5_joint", "leg_left_6_joint"]')


def rcase(id: str, robot, *must: str, **kw):
    return pytest.param(RobotCase(id, robot, must, **kw), id=id)


ROBOT_CASES = [
    # finding the file
    rcase("unknown-robot-name", lambda f: "nao", "'nao'", "hrp2-lipm", "talos", names_file=False),
    rcase("missing-robot-file", _missing, "no such robot file"),
    rcase("robot-file-is-a-directory", _directory, "is a directory"),
    # reading it
    rcase("invalid-toml", edit(TALOS, "xmin = -0.111", "xmin = -0.111 mm"), "TOML", "line "),
    rcase("not-utf8", TALOS.encode("utf-8") + b"# \xff\n", "UTF-8"),
    rcase("missing-sole-table", drop_table(TALOS, "[sole]"), "[sole]"),
    rcase("missing-key-sole-frame", edit(TALOS, 'sole_frame = "left_sole_link"\n', ""), "legs.left.sole_frame"),
    rcase("missing-key-urdf", edit(TALOS, 'urdf = "talos_data/robots/talos_reduced.urdf"\n', ""), "model.urdf"),
    rcase("wrong-type", edit(TALOS, "xmin = -0.111", 'xmin = "-0.111"'), "sole.xmin", "float"),
    rcase("empty-sole-rectangle", edit(TALOS, "xmin = -0.111", "xmin = 0.2"), "sole", "xmin < xmax"),
    rcase("wrong-model-kind", edit(TALOS, 'kind = "multibody"', 'kind = "rigid"'), "model.kind", "'rigid'",
          "multibody", "point-mass"),
    rcase("bad-zmp-start", edit(TALOS, 'kind = "multibody"', 'kind = "multibody"\nzmp_start = "ankle"'),
          "model.zmp_start", "'ankle'"),
    rcase("joints-not-a-list", edit(TALOS, TALOS_LEG, 'joints = "leg_left_1_joint"'), "legs.left.joints"),
    # names the model does not have
    rcase("unknown-leg-joint", edit(TALOS, '"leg_left_4_joint"', '"leg_left_knee_joint"'),
          "legs.left.joints", "'leg_left_knee_joint'", "leg_left_4_joint", "leg_right_4_joint"),
    rcase("leg-joint-not-one-dof", edit(TALOS, '"leg_left_1_joint"', '"root_joint"'), "legs.left.joints",
          "root_joint"),
    rcase("unknown-sole-frame", edit(TALOS, '"left_sole_link"', '"left_foot_link"'), "legs.left.sole_frame",
          "'left_foot_link'", "left_sole_link"),
    rcase("unknown-arm-swing-joint", edit(TALOS, '"arm_left_1_joint"', '"arm_left_swing_joint"'),
          "arm_swing.left_joint", "'arm_left_swing_joint'", "arm_left_1_joint"),
    rcase("unknown-hand-frame", edit(TALOS, '"gripper_right_base_link"', '"right_hand"'),
          "arm_swing.right_hand_frame", "'right_hand'", "gripper_right_base_link"),
    rcase("urdf-not-in-example-robot-data", edit(TALOS, "talos_reduced.urdf", "talos_nope.urdf"),
          "model.urdf", "talos_nope.urdf", "example-robot-data"),
    rcase("srdf-not-in-example-robot-data", edit(TALOS, "srdf/talos.srdf", "srdf/nope.srdf"),
          "model.srdf", "nope.srdf", "example-robot-data"),
    rcase("reference-pose-not-in-srdf", edit(TALOS, '"half_sitting"', '"standing"'), "model.reference_pose",
          "'standing'", "half_sitting"),
    # point-mass robots
    rcase("point-mass-com-of-two-numbers", edit(HRP2, "com = [0.0135653, 0.0015359, 0.807709]",
                                                "com = [0.0135653, 0.807709]"), "model.com", "3 numbers"),
    rcase("point-mass-negative-mass", edit(HRP2, "mass = 58.0", "mass = -58.0"), "model.mass", "> 0"),
    rcase("point-mass-missing-sole-position", edit(HRP2, "sole_position = [0.0094903, -0.095, 0.0]\n", ""),
          "legs.right.sole_position"),
    # again towards an empty output folder: reading the file, and checking it against the model
    rcase("invalid-toml-fresh-output", edit(TALOS, "xmin = -0.111", "xmin = -0.111 mm"), "TOML", fresh=True),
    rcase("unknown-leg-joint-fresh-output", edit(TALOS, '"leg_left_4_joint"', '"leg_left_knee_joint"'),
          "legs.left.joints", "leg_left_4_joint", fresh=True),
]


@pytest.mark.parametrize("c", ROBOT_CASES)
def test_robot_file_error(ran: dict[str, Ran], c: RobotCase) -> None:
    r = ran[c.id]
    msg = assert_one_line_error(r.run)
    if c.names_file:
        assert c.robot_path(r.folder) in msg, f"the message does not name the robot file: {msg!r}"
    for s in c.must:
        assert s in msg, f"{s!r} missing from: {msg!r}"
    out = r.folder / "out"
    if c.fresh:
        assert sorted(p.name for p in out.iterdir()) == [], "a failed run wrote into the output folder"
    else:
        assert sorted(p.name for p in out.iterdir()) == ["walk.h5"], "a failed run left a file beside the output"
        assert (out / "walk.h5").read_bytes() == OLD_CONTENT, "a failed run changed the existing output file"
    assert temp_files(r.folder) == [], "a temporary file was left behind"


@pytest.mark.parametrize("c", [
    pytest.param(ValidRobot("valid-talos-copy", TALOS), id="valid-talos-copy"),
    pytest.param(ValidRobot("valid-hrp2-lipm-copy", HRP2), id="valid-hrp2-lipm-copy"),
])
def test_valid_robot_file_copy_plans(ran: dict[str, Ran], c: ValidRobot) -> None:
    """Controls: the unbroken copies the cases start from are valid robot files, wherever they are."""
    r = ran[c.id]
    assert r.run.code == 0 and r.run.err == "", r.run.shown()
    out = r.folder / "out"
    assert sorted(p.name for p in out.iterdir()) == ["walk.h5"]
    assert (out / "walk.h5").read_bytes()[:8] == HDF5_SIGNATURE
    assert temp_files(r.folder) == []
