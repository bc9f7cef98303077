"""The step stack: jrl-walkgen's step conventions, worked examples and analytic cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hwpg_cli.language.parser import parse_text
from hwpg_cli.language.tokens import Location
from hwpg_cli.plugins import load_plugins
from hwpg_cli.steps.arc import arc_steps
from hwpg_cli.steps.footsteps import LEFT, RIGHT, Pose2D, RelativeStep
from hwpg_cli.steps.step_stack import build_step_plan, relative_steps
from hwpg_cli.steps.timeline import build_timeline

L = Location("t", 1, 1)


@pytest.fixture(autouse=True, scope="module")
def plugins():
    load_plugins()


def test_arc_worked_example_of_jrl_walkgen():
    # :supportfoot 1, :arc 0.0 0.75 30.0 -1, :lastsupport (REFERENCE-BEHAVIOUR.md; jrl-walkgen's formula)
    state = parse_text(":supportfoot 1\n:arc 0.0 0.75 30.0 -1\n:lastsupport\n:finish\n", "t")
    rel = relative_steps(state, half_spacing=0.095)
    got = [(s.x, s.y, s.yaw) for s in rel]
    expected = [(0.0, 0.095, 0.0), (0.130128, -0.203056, 11.459156), (0.167876, 0.173156, 11.459156),
                (0.080751, -0.194997, 7.081688), (0.0, 0.19, 0.0)]
    np.testing.assert_allclose(got, expected, atol=1e-6)
    # two chords of 0.15 m of arc on the middle radius and one of 0.0927 m: 30 degrees in all
    assert sum(s.yaw for s in rel) == pytest.approx(30.0)
    a = math.radians(11.459156)
    assert a * 0.75 == pytest.approx(0.15, abs=1e-6)


def test_arc_feet_lie_on_the_inner_and_outer_radii():
    state = parse_text(":supportfoot 1\n:arc 0.0 0.75 30.0 -1\n:lastsupport\n:finish\n", "t")
    rel = relative_steps(state, half_spacing=0.085)
    plan = build_step_plan(rel, Pose2D(0.0, 0.085, 0.0), Pose2D(0.0, -0.085, 0.0), 0.78, 0.02)
    centre = np.array([0.0, 0.75])  # the arc's centre: 0.75 m left of the midpoint between the feet
    for st in plan.steps[:-1]:
        r = np.hypot(st.target.x - centre[0], st.target.y - centre[1])
        assert r == pytest.approx(0.75 + (0.085 if st.side == RIGHT else -0.085), abs=1e-9)


def test_right_turning_arc_is_the_mirror_image():
    left = arc_steps(0.0, 0.75, 30.0, -1, previous=[RelativeStep(0, 0.095, 0, L)], half_spacing=0.095, loc=L)
    right = arc_steps(0.0, -0.75, 30.0, 1, previous=[RelativeStep(0, -0.095, 0, L)], half_spacing=0.095, loc=L)
    for a, b in zip(left, right):
        assert (b.x, b.y, b.yaw) == pytest.approx((a.x, -a.y, -a.yaw))


def test_steps_are_expressed_in_the_new_support_frame():
    # a 90° turn: the offset (0.2, 0.17) is rotated by the NEW yaw
    rel = [RelativeStep(0.0, -0.085, 0.0, L), RelativeStep(0.2, 0.17, 90.0, L), RelativeStep(0.0, -0.17, 0.0, L)]
    plan = build_step_plan(rel, Pose2D(0.0, 0.085, 0.0), Pose2D(0.0, -0.085, 0.0), 0.78, 0.02)
    first, second = plan.steps
    assert first.side == LEFT and first.support == Pose2D(0.0, -0.085, 0.0)
    assert (first.target.x, first.target.y) == pytest.approx((-0.17, -0.085 + 0.2))
    assert first.target.yaw == pytest.approx(math.pi / 2)
    # the right foot then lands beside the left, across the new heading
    assert (second.target.x, second.target.y) == pytest.approx((-0.17 + 0.17, 0.115))
    # the ZMP chain follows the same steps from its own origin
    assert (first.zmp_support.x, first.zmp_support.y) == pytest.approx((0.0, -0.085))
    assert (first.zmp_target.x, first.zmp_target.y) == pytest.approx((-0.17, 0.115))


def test_first_step_sign_picks_the_first_support():
    rel = [RelativeStep(0.0, 0.085, 0.0, L), RelativeStep(0.2, -0.17, 0.0, L)]
    plan = build_step_plan(rel, Pose2D(0.0, 0.085, 0.0), Pose2D(0.0, -0.085, 0.0), 0.78, 0.02)
    assert plan.first_support == LEFT and plan.steps[0].side == RIGHT


def test_lastsupport_after_stepseq_style_steps():
    state = parse_text(":supportfoot -1\n:lastsupport\n:finish\n", "t")
    rel = relative_steps(state, half_spacing=0.085)
    assert [(s.x, s.y) for s in rel] == [(0.0, -0.085), (0.0, 0.17)]


def test_timeline_counts_samples_as_jrl_walkgen():
    rel = [RelativeStep(0.0, -0.105, 0.0, L)] + [RelativeStep(0.2, 0.21 if i % 2 == 0 else -0.21, 0.0, L)
                                                   for i in range(14)] + [RelativeStep(0.0, 0.21, 0.0, L)]
    plan = build_step_plan(rel, Pose2D(0.0094903, 0.095, 0), Pose2D(0.0094903, -0.095, 0), 0.78, 0.02)
    tl = build_timeline(plan, 0.005, 1.6, 0.02)
    assert tl.total == 640 + 15 * (4 + 156) + 2 + 960
    assert tl.rows == 3362
    assert [(ph.n_ds, ph.n_ss) for ph in tl.swings] == [(4, 156)] * 15


def test_walkmode5_times_reach_the_steps():
    state = parse_text(":walkmode 5\n:stepseq 0.0 -0.085 0.0 0.8 0.1 0.2 0.17 0.0 1.0 0.2 0.0 -0.17 0.0 0.9 0.3\n",
                       "t")
    rel = relative_steps(state, half_spacing=0.085)
    plan = build_step_plan(rel, Pose2D(0, 0.085, 0), Pose2D(0, -0.085, 0), 0.78, 0.02)
    assert [(s.tss, s.tds) for s in plan.steps] == [(1.0, 0.2), (0.9, 0.3)]
