"""Welded still joints: the robot pybullet loads has its mass where pinocchio puts it, joints bent or not.

Truth: pinocchio's whole-body centre of mass and sole frames of the original URDF at
the same configuration, with the welded joints (every joint outside the legs) at
random positions within their limits.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hwpg_cli.pipeline import load_robot
from hwpg_cli.robot.robot_file import load_robot_spec
from hwpg_cli.simulate.urdf import loadable_urdf
from hwpg_cli.simulate.weld import STILL_RANGE, still_joints
from hwpg_cli.simulate.world import World


def test_only_still_joints_outside_the_legs_are_welded():
    q = np.array([[0.1, 0.2, 0.3], [0.1, 0.25, 0.3], [0.1, 0.2, 0.3 + STILL_RANGE / 2]])
    assert still_joints(q, ["hip", "arm", "head"], never=["hip"]) == {"head": 0.3}


@pytest.mark.parametrize("robot", ["talos", "romeo", "g1"])
def test_welded_joints_keep_the_mass_where_pinocchio_puts_it(robot):
    spec = load_robot_spec(robot)
    model = load_robot(spec).model
    q = load_robot(spec).q_ref.copy()
    names = [str(model.names[i]) for i in range(2, model.njoints)]
    legs = {side: spec.legs[side].joints for side in ("left", "right")}
    rng = np.random.default_rng(7)
    lo, hi = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    bent = np.where(np.isfinite(lo) & np.isfinite(hi), lo + rng.uniform(0.2, 0.8, lo.size) * (hi - lo), 0.3)
    leg = np.isin(names, [j for js in legs.values() for j in js])
    q[7:] = np.where(leg, q[7:], bent)
    welded = still_joints(np.tile(q[7:], (2, 1)), names, never=[n for n, a in zip(names, leg) if a])
    assert len(welded) == len(names) - 12  # everything but the two 6-joint legs
    moving = [i for i, n in enumerate(names) if n not in welded]
    with loadable_urdf(spec, weld=welded) as (urdf, soles):
        world = World(urdf, [names[i] for i in moving], soles, legs)
    try:
        assert len(world.links) == len(moving)  # the welded and the fixed links were folded away
        world.set_state(np.concatenate([q[:7], q[7:][moving]]))
        sample = world.measure()
        data = model.createData()
        com = pin.centerOfMass(model, data, q)
        assert world.mass == pytest.approx(sum(i.mass for i in model.inertias), abs=1e-6)
        assert np.allclose(sample.com, com, atol=1e-6), sample.com - com
        assert np.allclose(sample.joint_positions, q[7:][moving], atol=1e-9)
    finally:
        world.close()
