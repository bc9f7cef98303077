"""Closed-form leg IK on Talos, and the numerical IK against it: forward-kinematics round trips, structure checks."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hwpg_cli.posture.leg_ik import LegGeometry, LegStructureError, solve_leg_ik
from hwpg_cli.posture.newton_ik import LegChain, solve_leg_ik_numeric
from hwpg_cli.robot.model_files import model_file

SIDES = ("left", "right")


def leg_joints(side: str) -> list[str]:
    return [f"leg_{side}_{i}_joint" for i in range(1, 7)]


@pytest.fixture(scope="module")
def talos():
    urdf = model_file("talos_data/robots/talos_reduced.urdf")
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    pin.loadReferenceConfigurations(model, str(model_file("talos_data/srdf/talos.srdf")))
    return model, model.referenceConfigurations["half_sitting"].copy()


def rpy_batch(rng, n, roll, pitch, yaw):
    """(n, 3, 3) rotations with uniform roll/pitch/yaw amplitudes [rad]."""
    a = rng.uniform(-1, 1, (n, 3)) * [roll, pitch, yaw]
    return np.array([pin.rpy.rpyToMatrix(*x) for x in a])


def random_targets(model, q_ref, n, seed=0):
    """Base and both soles perturbed from q_ref: a few cm, yaw up to 20 deg, roll/pitch 5 deg."""
    rng = np.random.default_rng(seed)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q_ref)
    base0 = pin.XYZQUATToSE3(q_ref[:7])
    base_pos = base0.translation + rng.uniform(-1, 1, (n, 3)) * [0.04, 0.04, 0.03]
    base_rot = base0.rotation @ rpy_batch(rng, n, 0.09, 0.09, np.radians(20))
    soles = {}
    for side in SIDES:
        s0 = data.oMf[model.getFrameId(f"{side}_sole_link")]
        lift = [0, 0, 0.03] * rng.uniform(0, 1, (n, 1))
        pos = s0.translation + rng.uniform(-1, 1, (n, 3)) * [0.05, 0.03, 0.0] + lift
        soles[side] = (pos, s0.rotation @ rpy_batch(rng, n, 0.09, 0.09, np.radians(20)))
    return base_pos, base_rot, soles


def full_configurations(q_ref, base_pos, base_rot, geoms, qs):
    """(n, nq) configurations: the base placed, each leg's joints set from qs[side]."""
    out = np.tile(q_ref, (len(base_pos), 1))
    out[:, :3] = base_pos
    out[:, 3:7] = [pin.Quaternion(r).coeffs() for r in base_rot]
    for side, geom in geoms.items():
        out[:, list(geom.q_indices)] = qs[side]
    return out


def sole_errors(model, configs, geoms, soles):
    """Max position [m] and rotation [rad] errors of the sole frames over all samples."""
    data = model.createData()
    ep = er = 0.0
    for k, q in enumerate(configs):
        pin.framesForwardKinematics(model, data, q)
        for side, geom in geoms.items():
            oMf = data.oMf[model.getFrameId(geom.sole_frame)]
            pos, rot = soles[side]
            ep = max(ep, np.linalg.norm(oMf.translation - pos[k]))
            er = max(er, np.linalg.norm(pin.log3(oMf.rotation.T @ rot[k])))
    return ep, er


def geometries(model):
    return {s: LegGeometry.from_model(model, leg_joints(s), f"{s}_sole_link") for s in SIDES}


def test_fk_round_trip_random_poses(talos):
    model, q_ref = talos
    geoms = geometries(model)
    base_pos, base_rot, soles = random_targets(model, q_ref, 300)
    qs = {}
    for side, geom in geoms.items():
        res = solve_leg_ik(geom, base_pos, base_rot, *soles[side])
        assert res.q.shape == (300, 6) and res.reachable.all()
        assert (res.q[:, 3] > 0).all() and (np.abs(res.q[:, 0]) < np.pi / 2).all()
        qs[side] = res.q
    ep, er = sole_errors(model, full_configurations(q_ref, base_pos, base_rot, geoms, qs), geoms, soles)
    assert ep < 1e-8 and er < 1e-8


def test_closed_form_matches_numerical(talos):
    """Where the closed form is within the limits, the numerical IK finds the same (knee-forward) solution."""
    model, q_ref = talos
    geoms = geometries(model)
    n = 400
    base_pos, base_rot, soles = random_targets(model, q_ref, n, seed=1)
    for side, geom in geoms.items():
        qc = solve_leg_ik(geom, base_pos, base_rot, *soles[side]).q
        ok = geom.within_limits(qc)
        assert ok.sum() > n // 2
        chain = LegChain.from_model(model, geom.joint_names, model.getFrameId(geom.sole_frame), q_ref)
        res = solve_leg_ik_numeric(chain, base_pos[ok], base_rot[ok], soles[side][0][ok], soles[side][1][ok])
        assert res.converged.all(), res.residual.max()
        np.testing.assert_allclose(res.q, qc[ok], atol=1e-7)
        # out of the limits, it stops on a limit and says so
        if (~ok).any():
            bad = solve_leg_ik_numeric(chain, base_pos[~ok], base_rot[~ok], soles[side][0][~ok], soles[side][1][~ok])
            assert not bad.converged.any() and bad.at_limit.any(axis=1).all()


def test_half_sitting_recovered(talos):
    model, q_ref = talos
    data = model.createData()
    pin.framesForwardKinematics(model, data, q_ref)
    base = pin.XYZQUATToSE3(q_ref[:7])
    for geom in geometries(model).values():
        sole = data.oMf[model.getFrameId(geom.sole_frame)]
        res = solve_leg_ik(geom, base.translation, base.rotation, sole.translation, sole.rotation)
        np.testing.assert_allclose(res.q[0], q_ref[list(geom.q_indices)], atol=1e-9)
        assert geom.within_limits(res.q).all()


def test_out_of_reach_flagged_and_finite(talos):
    model, q_ref = talos
    data = model.createData()
    pin.framesForwardKinematics(model, data, q_ref)
    base = pin.XYZQUATToSE3(q_ref[:7])
    geom = geometries(model)["left"]
    sole = data.oMf[model.getFrameId(geom.sole_frame)]
    hip = base.act(geom.hip_center)
    # reachable, 0.3 m too low, and almost at the hip (closer than thigh - shank)
    pos = np.array([sole.translation, sole.translation - [0, 0, 0.3], hip - [0, 0, 0.107 + 0.02]])
    rot = np.repeat(sole.rotation[None], 3, axis=0)
    res = solve_leg_ik(geom, base.translation, base.rotation, pos, rot)  # one base, broadcast
    assert res.reachable.tolist() == [True, False, False]
    assert np.isfinite(res.q).all()
    assert res.reach[1] > 1 > res.reach[0]
    assert res.q[1, 3] == pytest.approx(0.0, abs=1e-12)  # knee straight
    assert res.q[2, 3] == pytest.approx(np.pi, abs=1e-12)  # knee fully folded


def test_general_mount_signs_and_sole_offset(talos):
    """A rotated hip mount, a knee axis of opposite sign and an offset, rotated sole frame."""
    model0, q_ref = talos
    model = pin.Model(model0)
    j1, j4, j5 = (model.getJointId(f"leg_left_{i}_joint") for i in (1, 4, 5))
    mount = model.jointPlacements[j1]
    tilt = pin.rpy.rpyToMatrix(0.1, -0.05, 0.3)
    model.jointPlacements[j1] = pin.SE3(mount.rotation @ tilt, mount.translation)
    flip = pin.SE3(pin.rpy.rpyToMatrix(0, 0, np.pi), np.zeros(3))
    model.jointPlacements[j4] = model.jointPlacements[j4] * flip
    model.jointPlacements[j5] = flip.inverse() * model.jointPlacements[j5]
    fid = model.getFrameId("left_sole_link")
    sole_extra = pin.SE3(pin.rpy.rpyToMatrix(0.2, 0.1, -0.3), np.array([0.03, -0.01, 0.0]))
    model.frames[fid].placement = model.frames[fid].placement * sole_extra
    geom = LegGeometry.from_model(model, leg_joints("left"), "left_sole_link")
    assert geom.signs.tolist() == [1, 1, 1, -1, 1, 1]
    base_pos, base_rot, _ = random_targets(model, q_ref, 100, seed=2)
    # targets from the FK of random joint angles, so that they are reachable
    rng = np.random.default_rng(3)
    qs = q_ref[list(geom.q_indices)] + rng.uniform(-0.25, 0.25, (100, 6)) * [1, 1, 1, 0, 1, 1]
    qs[:, 3] = -rng.uniform(0.3, 1.5, 100)  # knee forward with the flipped axis
    configs = full_configurations(q_ref, base_pos, base_rot, {"left": geom}, {"left": qs})
    data = model.createData()
    pos, rot = [], []
    for q in configs:
        pin.framesForwardKinematics(model, data, q)
        pos.append(data.oMf[fid].translation.copy())
        rot.append(data.oMf[fid].rotation.copy())
    soles = {"left": (np.array(pos), np.array(rot))}
    res = solve_leg_ik(geom, base_pos, base_rot, *soles["left"])
    assert res.reachable.all()
    np.testing.assert_allclose(res.q, qs, atol=1e-9)  # the same branch comes back
    configs = full_configurations(q_ref, base_pos, base_rot, {"left": geom}, {"left": res.q})
    ep, er = sole_errors(model, configs, {"left": geom}, soles)
    assert ep < 1e-8 and er < 1e-8


def test_wrong_structure_raises(talos):
    model0, _ = talos
    with pytest.raises(LegStructureError, match="do not intersect|axes"):
        LegGeometry.from_model(model0, [f"arm_left_{i}_joint" for i in range(1, 7)], "arm_left_6_link")
    with pytest.raises(LegStructureError, match="6 joints"):
        LegGeometry.from_model(model0, leg_joints("left")[:5], "left_sole_link")
    with pytest.raises(LegStructureError, match="not attached"):
        LegGeometry.from_model(model0, leg_joints("left"), "right_sole_link")
    with pytest.raises(LegStructureError, match="not a child"):
        LegGeometry.from_model(model0, leg_joints("left")[:3] + leg_joints("right")[3:], "right_sole_link")
    model = pin.Model(model0)
    knee = model.getJointId("leg_left_4_joint")
    model.jointPlacements[knee] = model.jointPlacements[knee] * pin.SE3(np.eye(3), np.array([0.01, 0, 0]))
    with pytest.raises(LegStructureError, match="thigh .* not along the hip yaw axis"):
        LegGeometry.from_model(model, leg_joints("left"), "left_sole_link")
    model = pin.Model(model0)
    roll = model.getJointId("leg_left_2_joint")
    model.jointPlacements[roll] = pin.SE3(np.eye(3), np.array([0.0, 0.01, 0.0]))
    with pytest.raises(LegStructureError, match="hip .* do not intersect"):
        LegGeometry.from_model(model, leg_joints("left"), "left_sole_link")


def test_chunked_solution_is_the_same_as_in_pieces_and_puts_the_sole_there(talos):
    """Walks longer than a chunk (the solver works CHUNK samples at a time): the same angles as small
    pieces solved alone, one base broadcast against them all, and the soles where pinocchio puts them."""
    from hwpg_cli.posture.leg_ik import CHUNK

    model, q_ref = talos
    geoms = geometries(model)
    n = 2 * CHUNK + 7
    base_pos, base_rot, soles = random_targets(model, q_ref, n, seed=4)
    qs = {}
    for side, geom in geoms.items():
        whole = solve_leg_ik(geom, base_pos, base_rot, *soles[side])
        pieces = [solve_leg_ik(geom, base_pos[k:k + 97], base_rot[k:k + 97], soles[side][0][k:k + 97],
                               soles[side][1][k:k + 97]) for k in range(0, n, 97)]
        assert np.array_equal(whole.q, np.concatenate([p.q for p in pieces]))
        assert np.array_equal(whole.reach, np.concatenate([p.reach for p in pieces]))
        one_base = solve_leg_ik(geom, base_pos[5], base_rot[5], *soles[side])
        assert one_base.q.shape == (n, 6)
        assert np.array_equal(one_base.q[5], whole.q[5])
        qs[side] = whole.q
    k = np.arange(0, n, 41)
    configs = full_configurations(q_ref, base_pos[k], base_rot[k], geoms, {s: q[k] for s, q in qs.items()})
    ep, er = sole_errors(model, configs, geoms, {s: (p[k], r[k]) for s, (p, r) in soles.items()})
    assert ep < 1e-8 and er < 1e-8
