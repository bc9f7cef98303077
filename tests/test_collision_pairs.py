"""Self-collision as the robot is built: joined links and pairs touching in the reference pose are left out.

The truth: the URDF's own joints (parent and child links), and pinocchio/coal
distances computed here at chosen configurations.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from hwpg_cli.pipeline import load_robot
from hwpg_cli.robot.model_paths import package_dirs
from hwpg_cli.robot.robot_file import load_robot_spec
from hwpg_cli.validation.collision import CollisionModel, collision_model
from hwpg_cli.validation.collision_pairs import JOINED, TOUCHING, excluded_text


@pytest.fixture(scope="module")
def g1():
    robot = load_robot(load_robot_spec("g1"))
    return robot, collision_model(robot)


def link_of(geometry_name: str) -> str:
    return geometry_name.rsplit("_", 1)[0]


def test_links_joined_by_a_urdf_joint_are_left_out(g1):
    robot, cm = g1
    root = ET.parse(robot.urdf_path).getroot()
    joined = {frozenset((j.find("parent").get("link"), j.find("child").get("link")))
              for j in root.iter("joint") if j.get("type") != "fixed"}
    kept = {frozenset((link_of(a), link_of(b))) for a, b in cm.pair_names}
    assert not kept & joined
    assert "left_hip_pitch_link_0 – left_hip_roll_link_0" in cm.excluded
    assert len(cm.selection.excluded[JOINED]) >= 12


def test_kept_pairs_are_apart_in_the_reference_pose_and_contact_in_the_walk_still_fails(g1):
    robot, cm = g1
    q = np.repeat(robot.q_ref[None], 2, axis=0)
    # second sample: both hips rolled inward, the legs cross
    for side, sign in (("left", -1.0), ("right", 1.0)):
        iq = robot.legs[side].q_idx[1]
        q[1, iq] = sign * 0.5
    best, which, _ = cm.distances(robot.model, q, 1, 0.05)
    assert best[0] > 0
    assert best[1] < 0
    a, b = cm.pair_names[int(which[1])]
    assert "left" in a + b and "right" in a + b


def test_pairs_touching_in_the_reference_pose_are_left_out_and_listed(g1):
    robot, _ = g1
    crossed = robot.q_ref.copy()
    crossed[robot.legs["left"].q_idx[1]] = -0.5
    crossed[robot.legs["right"].q_idx[1]] = 0.5
    legs = {j for s in ("left", "right") for j in robot.legs[s].joint_ids}
    cm = CollisionModel(robot.model, robot.urdf_path, None, package_dirs(robot.urdf_path), legs, crossed, 0.0)
    touching = cm.selection.excluded[TOUCHING]
    assert touching
    assert "touching in the reference pose" in cm.excluded
    # measured independently: each of those pairs is in contact at that pose, every kept one is not
    best, _, _ = cm.distances(robot.model, crossed[None], 1, 0.05)
    assert best[0] > 0
    gm = pin.buildGeomFromUrdf(robot.model, str(robot.urdf_path), pin.GeometryType.COLLISION,
                               package_dirs=package_dirs(robot.urdf_path))
    for g in gm.geometryObjects:
        if hasattr(g.geometry, "buildConvexRepresentation"):
            g.geometry.buildConvexRepresentation(False)
            g.geometry = g.geometry.convex
    for a, b in touching:
        gm.addCollisionPair(pin.CollisionPair(a, b))
    gd = pin.GeometryData(gm)
    pin.computeDistances(robot.model, robot.model.createData(), gm, gd, crossed)
    assert max(r.min_distance for r in gd.distanceResults) <= 0.0
    assert excluded_text(cm.selection, [g.name for g in gm.geometryObjects]) == cm.excluded


def test_talos_pairs_unchanged_by_the_rules():
    """Talos's SRDF already disables its adjacent pairs: the built-in rules leave nothing more out."""
    from hwpg_cli.validation.collision_pairs import below

    robot = load_robot(load_robot_spec("talos"))
    cm = collision_model(robot)
    assert cm.selection.excluded[TOUCHING] == ()
    # the pairs as before the rules: every leg pair the SRDF does not disable
    gm = pin.buildGeomFromUrdf(robot.model, str(robot.urdf_path), pin.GeometryType.COLLISION,
                               package_dirs=package_dirs(robot.urdf_path))
    gm.addAllCollisionPairs()
    pin.removeCollisionPairs(robot.model, gm, str(robot.srdf_path))
    legs = {j for s in ("left", "right") for j in robot.legs[s].joint_ids}
    on_leg = [below(robot.model, g.parentJoint, legs) for g in gm.geometryObjects]
    before = sum(1 for cp in gm.collisionPairs if on_leg[cp.first] or on_leg[cp.second])
    assert len(cm.pair_names) == before
