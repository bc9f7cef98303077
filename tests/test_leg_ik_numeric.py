"""The numerical leg IK on Unitree G1 (axes that do not meet): pinocchio's forward kinematics is the truth.

Checked: the sole poses it returns are where pinocchio puts the sole for those
joints, every joint is within its limits, the straight knee and a joint limit
are reported with the true hip–ankle distance and the joint's name, and a
plan on G1 puts the soles where /feet says.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hwpg_cli.pipeline import load_robot
from hwpg_cli.posture.leg_ik import LegGeometry, LegStructureError
from hwpg_cli.posture.newton_ik import LegChain, solve_leg_ik_numeric, why_unreachable
from hwpg_cli.robot.robot_file import load_robot_spec


@pytest.fixture(scope="module")
def g1():
    robot = load_robot(load_robot_spec("g1"))
    chains = {s: LegChain.from_model(robot.model, robot.legs[s].joint_names, robot.legs[s].sole_frame_id,
                                     robot.q_ref) for s in ("left", "right")}
    return robot, chains


def targets(robot, side, n, seed=0, yaw=0.26):
    rng = np.random.default_rng(seed)
    base0 = pin.XYZQUATToSE3(robot.q_ref[:7])
    sole0 = robot.sole_placements(robot.q_ref)[0 if side == "left" else 1]

    def rot(amp):
        return np.array([pin.rpy.rpyToMatrix(*x) for x in rng.uniform(-1, 1, (n, 3)) * amp])

    base_pos = base0.translation + rng.uniform(-1, 1, (n, 3)) * [0.04, 0.03, 0.03]
    base_rot = base0.rotation @ rot([0.05, 0.05, yaw])
    sole_pos = sole0.translation + rng.uniform(-1, 1, (n, 3)) * [0.08, 0.03, 0.0] + [0, 0, 0.05] * rng.uniform(
        0, 1, (n, 1))
    return base_pos, base_rot, sole_pos, sole0.rotation @ rot([0.1, 0.1, yaw])


def fk_soles(robot, side, q_leg, base_pos, base_rot):
    model, data = robot.model, robot.model.createData()
    out_p, out_r = [], []
    for k in range(q_leg.shape[0]):
        q = robot.q_ref.copy()
        q[:3], q[3:7] = base_pos[k], pin.Quaternion(base_rot[k]).coeffs()
        q[robot.legs[side].q_idx] = q_leg[k]
        pin.framesForwardKinematics(model, data, q)
        M = data.oMf[robot.legs[side].sole_frame_id]
        out_p.append(M.translation.copy())
        out_r.append(M.rotation.copy())
    return np.array(out_p), np.array(out_r)


def test_g1_legs_need_the_numerical_ik(g1):
    robot, _ = g1
    with pytest.raises(LegStructureError, match="do not intersect"):
        LegGeometry.from_model(robot.model, robot.legs["left"].joint_names, robot.legs["left"].sole_frame_name)


@pytest.mark.parametrize("side", ["left", "right"])
def test_sole_poses_match_forward_kinematics_and_joints_stay_in_limits(g1, side):
    robot, chains = g1
    chain = chains[side]
    tg = targets(robot, side, 300, seed=1 if side == "left" else 2)
    res = solve_leg_ik_numeric(chain, *tg)
    assert res.converged.mean() > 0.9  # a few targets are beyond the ankle's limits
    assert (res.q >= chain.lower - 1e-12).all() and (res.q <= chain.upper + 1e-12).all()
    p, r = fk_soles(robot, side, res.q, tg[0], tg[1])
    ok = res.converged
    assert np.abs(p[ok] - tg[2][ok]).max() < 1e-8
    assert max(np.linalg.norm(pin.log3(a.T @ b)) for a, b in zip(r[ok], tg[3][ok])) < 1e-8
    # the unsolved ones stopped on a limit, and the message names the joint and the limit
    for k in np.flatnonzero(~ok)[:3]:
        assert res.at_limit[k].any()
        name = chain.joint_names[int(np.argmax(res.at_limit[k]))]
        assert name in why_unreachable(chain, res, k)
    # the knee stays forward (the reference pose's branch)
    assert (res.q[ok, 3] > 0).all()


def test_straight_knee_reports_the_true_hip_ankle_distance(g1):
    robot, chains = g1
    chain = chains["left"]
    base = pin.XYZQUATToSE3(robot.q_ref[:7])
    sole = robot.sole_placements(robot.q_ref)[0]
    pos = np.array([sole.translation, sole.translation - [0, 0, 0.25]])
    rot = np.repeat(sole.rotation[None], 2, axis=0)
    res = solve_leg_ik_numeric(chain, base.translation, base.rotation, pos, rot)
    assert res.converged.tolist() == [True, False]
    assert np.isfinite(res.q).all()
    # the truth: hip = the hip pitch joint's origin, ankle = the ankle roll joint's origin under the target
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_ref)
    hip = data.oMi[robot.legs["left"].joint_ids[0]].translation
    ankle = data.oMi[robot.legs["left"].joint_ids[-1]].translation - [0, 0, 0.25]
    true = float(np.linalg.norm(ankle - hip))
    assert res.distance[1] == pytest.approx(true, abs=1e-9)
    assert true > chain.longest
    msg = why_unreachable(chain, res, 1)
    assert f"{true:.4f} m" in msg and "longer than the straight leg" in msg


@pytest.mark.parametrize("knee", [0.0, 0.02, 0.1])
def test_straight_and_nearly_straight_knee_targets_are_solved(g1, knee):
    """A pose with the knee (almost) straight is reached exactly, although the Jacobian is singular there."""
    robot, chains = g1
    leg = robot.legs["left"]
    q = robot.q_ref.copy()
    q[leg.q_idx] = [-knee / 2, 0.0, 0.0, knee, -knee / 2, 0.0]
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    sole, base = data.oMf[leg.sole_frame_id], pin.XYZQUATToSE3(q[:7])
    res = solve_leg_ik_numeric(chains["left"], base.translation, base.rotation, sole.translation, sole.rotation)
    assert res.converged.all()
    np.testing.assert_allclose(res.q[0], q[leg.q_idx], atol=1e-4)


def test_longest_reach_bounds_random_leg_configurations(g1):
    """No leg configuration within the limits puts the ankle farther from the hip than ``longest`` says."""
    robot, chains = g1
    chain, leg = chains["left"], robot.legs["left"]
    rng = np.random.default_rng(3)
    data = robot.model.createData()
    q = pin.neutral(robot.model)
    best = 0.0
    for _ in range(3000):
        q[leg.q_idx] = rng.uniform(np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi))
        pin.forwardKinematics(robot.model, data, q)
        best = max(best, float(np.linalg.norm(data.oMi[leg.joint_ids[-1]].translation
                                              - data.oMi[leg.joint_ids[0]].translation)))
    assert best <= chain.longest + 1e-9
    assert best > chain.longest - 0.02


def test_g1_plan_puts_the_soles_on_feet(tmp_path):
    """A whole plan on G1: forward kinematics of /joints/q against /feet (a second, independent FK)."""
    import h5py

    from hwpg_cli.planning import plan_one

    out = tmp_path / "g1.h5"
    spec = load_robot_spec("g1")
    plan_one(__import__("pathlib").Path(__file__).parents[1] / "commands" / "walk-forward.txt", out, spec, ())
    robot = load_robot(spec)
    data = robot.model.createData()
    with h5py.File(out) as f:
        q = f["joints/q"][:]
        feet = {s: f[f"feet/{s}/position"][:] for s in ("left", "right")}
    worst = 0.0
    for k in range(0, q.shape[0], 7):
        pin.framesForwardKinematics(robot.model, data, q[k])
        for s in ("left", "right"):
            worst = max(worst, float(np.linalg.norm(data.oMf[robot.legs[s].sole_frame_id].translation - feet[s][k])))
    assert worst < 1e-7


@pytest.mark.parametrize("rank", [6, 5, 3])
def test_damped_normal_equations_solved_on_rows_of_samples_as_lapack_does(rank):
    """The Gauss-Newton step's 6 x 6 systems (J^T J + damping I) x = g, solved for every sample at once by
    Cholesky samples last, against numpy's LU solve: full-rank and rank-deficient J (a straight knee),
    dampings from 1e-12 (converged samples) to 1."""
    from hwpg_cli.posture.newton_ik import _cholesky_solve

    rng = np.random.default_rng(rank)
    n = 500
    J = rng.normal(size=(n, 6, rank)) @ rng.normal(size=(n, rank, 6))  # (N, 6 errors, 6 joints)
    damping = 10.0 ** rng.uniform(-12, 0, n)
    g = rng.normal(size=(n, 6))
    H = np.einsum("nki,nkj->nij", J, J)
    got = _cholesky_solve(np.moveaxis(H, 0, -1), g.T, damping).T
    ref = np.linalg.solve(H + damping[:, None, None] * np.eye(6), g[..., None])[..., 0]
    # both backward stable: a residual of rounding size against the system's size (normwise backward
    # error), and the same solution where the system is well conditioned
    A = H + damping[:, None, None] * np.eye(6)
    residual = np.linalg.norm(np.einsum("nij,nj->ni", A, got) - g, axis=1)
    scale = np.linalg.norm(A, 2, axis=(1, 2)) * np.linalg.norm(got, axis=1) + np.linalg.norm(g, axis=1)
    assert (residual / scale).max() < 1e-14
    good = np.linalg.cond(A) < 1e6
    assert good.sum() > n // 5
    assert np.allclose(got[good], ref[good], rtol=1e-8, atol=1e-12)
