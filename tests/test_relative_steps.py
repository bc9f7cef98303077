"""Walks that fit the robot: ``:steps`` takes the foot spacing from the robot, ``[walk]`` the gait.

Truth: the spacing of each robot's reference pose measured here with pinocchio, and
the robot file's own ``[walk]`` numbers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hwpg_cli.errors import RobotFileError, ScriptError
from hwpg_cli.language.parser import parse_text
from hwpg_cli.pipeline import PatternGenerator, load_robot
from hwpg_cli.plugins import load_plugins
from hwpg_cli.robot.robot_file import load_robot_spec, parse_robot_spec
from hwpg_cli.robot.walk_defaults import walk_defaults_state
from hwpg_cli.steps.step_stack import relative_steps

ROOT = Path(__file__).resolve().parents[1]
load_plugins()


def test_steps_use_the_given_spacing():
    state = parse_text(":supportfoot -1\n:steps 0.2 0 0 0.2 0.02 0 0.1 0 5\n:lastsupport\n:finish\n", "w.txt")
    rel = relative_steps(state, 0.1185)
    assert [s.y for s in rel] == pytest.approx([-0.1185, 0.237, -0.257, 0.237, -0.237])
    assert [s.x for s in rel] == pytest.approx([0.0, 0.2, 0.2, 0.1, 0.0])
    assert rel[3].yaw == 5


@pytest.mark.parametrize("robot", ["talos", "g1"])
def test_steps_walk_equals_stepseq_with_the_robot_spacing(robot):
    """The same walk written with the robot's own spacing hard-coded in :stepseq plans the same feet."""
    spec = load_robot_spec(robot)
    r = load_robot(spec)
    left, right = r.sole_placements(r.q_ref)
    w = float(np.linalg.norm(left.translation[:2] - right.translation[:2]))
    rel = parse_text(":supportfoot -1\n:steps 0.1 0 0 0.1 0 0\n:lastsupport\n:finish\n", "a.txt",
                     state=walk_defaults_state(spec, "a.txt"))
    seq = parse_text(f":stepseq 0 {-w / 2!r} 0 0.1 {w!r} 0 0.1 {-w!r} 0 0 {w!r} 0\n", "b.txt",
                     state=walk_defaults_state(spec, "b.txt"))
    a, b = PatternGenerator(spec, rel, r).run(), PatternGenerator(spec, seq, r).run()
    for side in ("left", "right"):
        np.testing.assert_allclose(a.feet.side(side).position, b.feet.side(side).position, atol=1e-12)


def test_steps_errors_are_located():
    with pytest.raises(ScriptError, match=r"w.txt:1:27: error: :steps dy -0.3 m crosses the feet"):
        relative_steps(parse_text(":supportfoot 1 :steps 0.1 -0.3 0 :finish\n", "w.txt"), 0.1)
    with pytest.raises(ScriptError, match=":steps before any support foot"):
        relative_steps(parse_text(":steps 0.1 0 0 :finish\n", "w.txt"), 0.1)


def test_robot_walk_table_sets_defaults_the_script_overrides():
    spec = load_robot_spec("g1")
    assert spec.walk == {"comheight": 0.62, "singlesupporttime": 0.6, "doublesupporttime": 0.1, "stepheight": 0.04,
                         "armparameters": 0.0}
    state = parse_text(":supportfoot -1 :steps 0.1 0 0 :lastsupport :finish\n", "w.txt",
                       state=walk_defaults_state(spec, "w.txt"))
    assert state.values["comheight"] == 0.62 and state.values["singlesupporttime"] == 0.6
    state = parse_text(":singlesupporttime 0.8\n:supportfoot -1 :steps 0.1 0 0 :lastsupport :finish\n", "w.txt",
                       state=walk_defaults_state(spec, "w.txt"))
    assert state.values["singlesupporttime"] == 0.8 and state.values["stepheight"] == 0.04


@pytest.mark.parametrize("walk, key", [("speed = 1.0", "walk.speed"), ("stepheight = -0.1", "walk.stepheight"),
                                       ('stepheight = "low"', "walk.stepheight")])
def test_robot_walk_table_errors(walk, key):
    text = (ROOT / "robots" / "g1.toml").read_text().replace("stepheight = 0.04", walk)
    with pytest.raises(RobotFileError, match=key):
        walk_defaults_state(parse_robot_spec(text, "g1-edited.toml"), "w.txt")
