"""The self-collision check by conservative advancement against the exhaustive check (every pair, every sample)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hwpg_cli.language.parser import parse_text
from hwpg_cli.pipeline import PatternGenerator
from hwpg_cli.plugins import load_plugins
from hwpg_cli.robot.multibody import MultibodyRobot
from hwpg_cli.robot.robot_file import load_robot_spec
from hwpg_cli.validation.collision import collision_model

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def talos():
    robot = MultibodyRobot(load_robot_spec("talos"))
    return robot, collision_model(robot)


def swinging_legs(robot, n: int = 1200, swings: float = 3.0) -> np.ndarray:
    """Hips pitching in opposition (a walk's swing) while the hip rolls close the feet in
    until they collide, the base moving forward: a thigh pair passes within 12 mm all along."""
    m, t = robot.model, np.linspace(0.0, 1.0, n)
    q = np.repeat(robot.q_ref[None], n, axis=0)
    q[:, 0] += 0.5 * t

    def idx(name):
        return m.joints[m.getJointId(name)].idx_q
    swing = 0.35 * np.sin(2 * np.pi * swings * t)
    q[:, idx("leg_left_3_joint")] += swing
    q[:, idx("leg_right_3_joint")] -= swing
    roll = 0.02 - 0.07 * t  # negative: the feet come together (they touch at about −0.02 rad)
    q[:, idx("leg_left_2_joint")] += roll
    q[:, idx("leg_right_2_joint")] -= roll
    return q


def gjk_tolerance(cm) -> float:
    """How exactly coal's GJK measures a distance [m] (its request's tolerance, 1e-6 by default):
    the same pair at the same configuration, measured alone or among all pairs, agrees only to it."""
    import pinocchio as pin

    return float(pin.GeometryData(cm.geom_model).distanceRequests[0].gjk_tolerance)


def same_as_exhaustive(robot, cm, q, threshold=0.0):
    fast, which, cost = cm.distances(robot.model, q, False, threshold)
    full, full_which, _ = cm.distances(robot.model, q, True, threshold)
    tol = gjk_tolerance(cm)
    k = int(np.argmin(full))
    assert np.nanmin(fast) == pytest.approx(full[k], abs=tol)
    assert int(np.nanargmin(fast)) == k and which[k] == full_which[k]
    # every sample at or below the level (threshold or minimum) is measured, and what is
    # measured is the exhaustive value
    measured = np.isfinite(fast)
    assert measured[full <= cost["level"]].all()
    np.testing.assert_allclose(fast[measured], full[measured], rtol=0, atol=tol)
    assert np.array_equal(np.where(measured, fast, np.inf) <= threshold, full <= threshold)
    # the point of it: at least ten times fewer distances than the exhaustive check
    assert cost["measured"] * 10 <= q.shape[0] * len(cm.pair_names)
    # elsewhere a lower bound: never above the exhaustive distance (GJK's tolerance aside)
    b = cm.bounds(robot.model, q, False, threshold)
    assert np.array_equal(b.exact, measured) and np.isfinite(b.bound).all()
    assert (b.bound <= full + tol).all()
    assert (b.bound[~b.exact] > full.min()).all()  # a bound is above the walk's minimum: its minimum is exact
    return full, cost
def test_legs_that_collide(talos):
    robot, cm = talos
    q = swinging_legs(robot)
    full, _ = same_as_exhaustive(robot, cm, q)
    assert (full < 0).sum() > 100  # an independent fact of the motion: the feet go into each other


def test_legs_that_come_within_millimetres(talos):
    robot, cm = talos
    q = swinging_legs(robot, swings=1.0)  # slower: about 1.5 mm of motion a sample where the feet pass
    full, _, _ = cm.distances(robot.model, q, True, 0.0)
    stop = int(np.argmax(full < 0.003))  # the first sample closer than 3 mm, the walk cut there
    full_near, _ = same_as_exhaustive(robot, cm, q[:stop + 1])
    assert 0.0 < full_near.min() < 0.003


def test_a_threshold_above_the_closest_distance_finds_every_close_sample(talos):
    robot, cm = talos
    q = swinging_legs(robot, 600)
    full, cost = same_as_exhaustive(robot, cm, q, threshold=0.03)
    assert cost["level"] == 0.03 and (full <= 0.03).sum() > 0


@pytest.mark.parametrize("script", ["talos-listing1.txt", "talos-step-over-15cm.txt"])
def test_planned_walks(talos, script):
    robot, cm = talos
    load_plugins()
    result = PatternGenerator(robot.spec, parse_text((ROOT / "commands" / script).read_text(), script), robot).run()
    same_as_exhaustive(robot, cm, result.motion.posture.q)
