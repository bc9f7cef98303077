"""The self-collision check's cheap bounds against what they bound, computed independently.

- the spheres' per-sample bound of a chunk (sweep.chunk_bounds), evaluated every 16 samples
  with the joints' steps bounding the stretches between, never above the bounding-sphere
  distance at any sample, nor above the exhaustive pair distance;
- how far a separating-axis bound can fall (sweep.Fall) never below what it does fall from one
  sample to the next, the bound recomputed at every sample from every hull vertex;
- the forward kinematics the self-collision check hands on are the feet and reach checks' own.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_collision_advancement import swinging_legs

from hwpg_cli.dynamics.batched import placements
from hwpg_cli.dynamics.tree import frozen, kinematic_tree
from hwpg_cli.robot.multibody import MultibodyRobot
from hwpg_cli.robot.robot_file import load_robot_spec
from hwpg_cli.validation.collision import collision_model
from hwpg_cli.validation.context import CheckContext, Kinematics
from hwpg_cli.validation.sweep import chunk_bounds


@pytest.fixture(scope="module")
def setup():
    robot = MultibodyRobot(load_robot_spec("talos"))
    cm = collision_model(robot)
    q = swinging_legs(robot, 900, swings=2.0)
    cm.bounds(robot.model, q[:2], False, 0.0)  # builds the pair geometry
    tree = frozen(kinematic_tree(robot.model), q)
    geo = cm._pair_geometry.welded(tree.welds)
    return robot, cm, q, geo, placements(tree, np.ascontiguousarray(q.T))


def _world(frames, j: int, x: np.ndarray) -> np.ndarray:
    """(N, k, 3) points x (k, 3) of joint j's frame in the world."""
    R, p = np.moveaxis(frames.rotation[j], 2, 0), frames.translation[j].T
    return np.einsum("nij,kj->nki", R, x) + p[:, None, :]


def test_sphere_bounds_stay_below_the_spheres_and_the_distances(setup):
    robot, cm, q, geo, frames = setup
    import pinocchio as pin

    level = 0.05
    bounds, floor = chunk_bounds(geo, frames, level)
    data, gd = robot.model.createData(), pin.GeometryData(cm.geom_model)
    every = np.empty((q.shape[0], len(cm.pair_names)))  # every pair's distance at every sample
    for k in range(q.shape[0]):
        pin.computeDistances(robot.model, data, cm.geom_model, gd, q[k])
        every[k] = [r.min_distance for r in gd.distanceResults]
    a, b = geo.pairs[:, 0], geo.pairs[:, 1]
    for p, pc in bounds.items():
        ca = _world(frames, int(geo.joint[a[p]]), geo.centre[a[p]][None])[:, 0]
        cb = _world(frames, int(geo.joint[b[p]]), geo.centre[b[p]][None])[:, 0]
        sphere = np.linalg.norm(ca - cb, axis=1) - geo.radius[a[p]] - geo.radius[b[p]]
        assert (pc.sphere <= sphere + 1e-12).all() and (pc.sphere <= every[:, p] + 1e-9).all()
    others = [p for p in range(len(cm.pair_names)) if p not in bounds]
    assert len(others) > 300 and floor > level and floor <= every[:, others].min() + 1e-9


def test_a_separating_axis_bound_falls_no_faster_than_its_bound(setup):
    robot, cm, q, geo, frames = setup
    bounds, _ = chunk_bounds(geo, frames, 0.05)
    checked = 0
    for p, pc in bounds.items():
        if pc.fall is None:
            continue
        ga, gb = (int(g) for g in geo.pairs[p])
        sa, sb = geo.support[ga], geo.support[gb]
        rng = np.random.default_rng(p)
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)  # any axis still in a's frame
        nw = np.einsum("ijn,j->ni", pc.Ra, n)  # (N, 3) the axis in the world
        xb = _world(frames, int(geo.joint[gb]), sb.vertices)  # (N, V, 3) B's vertices
        m = np.linalg.norm(nw, axis=1)  # the swept sphere and disc of B add to its extent along n
        low_b = np.einsum("nvi,ni->nv", xb, nw).min(axis=1) - (sb.sphere + sb.disc) * m
        high_a = sa.along(n[:, None])[0] + (nw * pc.pa.T).sum(axis=1)
        bound = low_b - high_a  # the separating-axis bound at every sample
        fall = pc.fall.since(0, q.shape[0])
        assert (np.abs(np.diff(bound)) <= np.diff(fall) + 1e-12).all()
        checked += 1
    assert checked >= 5


def test_the_collision_checks_forward_kinematics_are_the_feet_checks(setup):
    robot, cm, q, geo, frames = setup
    data = {"time": np.arange(q.shape[0]) * 0.005, "joints/q": q}
    own = Kinematics.compute(robot, q)
    ctx = CheckContext(data, {"multibody": True}, robot)
    from hwpg_cli.validation.collision import check_self_collision

    check_self_collision(ctx)
    handed = ctx.kinematics()
    for side in own.sole_position:
        for x, y in ((own.sole_position, handed.sole_position), (own.sole_rotation, handed.sole_rotation),
                     (own.parent_position, handed.parent_position), (own.parent_rotation, handed.parent_rotation)):
            assert np.array_equal(x[side], y[side])
