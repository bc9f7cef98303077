"""The batched multibody ZMP against pinocchio's computeCentroidalMomentumTimeVariation, sample by sample."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from hwpg_cli.dynamics.multibody_zmp import GRAVITY, multibody_zmp
from hwpg_cli.dynamics.tree import UnsupportedJoint, kinematic_tree
from hwpg_cli.language.parser import parse_text
from hwpg_cli.pipeline import PatternGenerator
from hwpg_cli.plugins import load_plugins
from hwpg_cli.robot.model_files import model_file
from hwpg_cli.robot.robot_file import builtin_robot_names, load_robot_spec

ROOT = Path(__file__).resolve().parents[1]
MULTIBODY = [n for n in builtin_robot_names() if load_robot_spec(n).multibody]


def pinocchio_zmp(model, q, v, a):
    """The reference: one pinocchio call per sample, ZMP from the centroidal momentum rate."""
    data = model.createData()
    zmp, com = np.empty((len(q), 2)), np.empty((len(q), 3))
    for k in range(len(q)):
        pin.computeCentroidalMomentumTimeVariation(model, data, q[k], v[k], a[k])
        dh, c = data.dhg.vector, data.com[0]
        f = dh[:3] + [0.0, 0.0, data.mass[0] * GRAVITY]
        n = np.cross(c, f) + dh[3:]
        zmp[k], com[k] = (-n[1] / f[2], n[0] / f[2]), c
    return zmp, com


def random_motion(model, n, seed, still=()):
    """n random configurations, velocities and accelerations; the joints ``still`` held fixed."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -1.0)
    hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, 1.0)
    q = np.array([pin.randomConfiguration(model, np.maximum(lo, -2.0), np.minimum(hi, 2.0)) for _ in range(n)])
    q[:, :3] = rng.normal(scale=0.5, size=(n, 3))
    q[:, 2] += 1.0  # keep the CoM above the ground: f_z > 0
    v = rng.normal(scale=0.5, size=(n, model.nv))
    a = rng.normal(scale=0.5, size=(n, model.nv))
    for name in still:
        jm = model.joints[model.getJointId(name)]
        q[:, jm.idx_q:jm.idx_q + jm.nq] = q[0, jm.idx_q:jm.idx_q + jm.nq]
        v[:, jm.idx_v], a[:, jm.idx_v] = 0.0, 0.0
    return q, v, a


def load_model(urdf: str):
    return pin.buildModelFromUrdf(str(model_file(urdf)), pin.JointModelFreeFlyer())


@pytest.mark.parametrize("robot", MULTIBODY)
def test_random_motions_match_pinocchio(robot):
    model = load_model(load_robot_spec(robot).urdf)
    q, v, a = random_motion(model, 300, seed=3)
    zmp, com = multibody_zmp(model, None, q, v, a)
    ref_zmp, ref_com = pinocchio_zmp(model, q, v, a)
    np.testing.assert_allclose(zmp, ref_zmp, rtol=0, atol=1e-9)
    np.testing.assert_allclose(com, ref_com, rtol=0, atol=1e-12)


@pytest.mark.parametrize("robot", MULTIBODY)
def test_still_joints_are_welded_exactly(robot):
    # arms and head held still (as hwpg holds them): their bodies are merged into their parents'
    model = load_model(load_robot_spec(robot).urdf)
    names = list(model.names[2:])
    still = names[len(names) // 3:]  # a third of the joints move, the rest are still
    q, v, a = random_motion(model, 200, seed=4, still=still)
    assert len(kinematic_tree(model).joints) == model.njoints - 1
    zmp, com = multibody_zmp(model, None, q, v, a)
    ref_zmp, ref_com = pinocchio_zmp(model, q, v, a)
    np.testing.assert_allclose(zmp, ref_zmp, rtol=0, atol=1e-9)
    np.testing.assert_allclose(com, ref_com, rtol=0, atol=1e-12)


@pytest.mark.parametrize("urdf", ["tiago_description/robots/tiago.urdf",        # prismatic, unbounded revolute
                                  "icub_description/robots/icub_reduced.urdf"])  # revolute about other axes
def test_other_joint_kinds_match_pinocchio(urdf):
    model = load_model(urdf)
    q, v, a = random_motion(model, 100, seed=5)
    zmp, _ = multibody_zmp(model, None, q, v, a)
    np.testing.assert_allclose(zmp, pinocchio_zmp(model, q, v, a)[0], rtol=0, atol=1e-9)


def test_a_joint_the_recursion_does_not_know_is_refused():
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.addJoint(1, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(UnsupportedJoint, match="ball"):
        kinematic_tree(model)


def test_a_root_placed_off_the_world_origin_is_refused():
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.1])), "root")
    with pytest.raises(UnsupportedJoint, match="root"):
        kinematic_tree(model)


@pytest.mark.parametrize("script", ["talos-listing1.txt", "talos-toe-gait.txt", "talos-step-over-15cm.txt",
                                    "talos-arc.txt"])
def test_planned_walks_match_pinocchio(script):
    load_plugins()
    spec = load_robot_spec("talos")
    result = PatternGenerator(spec, parse_text((ROOT / "commands" / script).read_text(), script),
                              keep_stage1=True).run()
    assert result.zmp_stage1 is result.motion_stage1.zmp
    for motion in (result.motion_stage1, result.motion):
        ref_zmp, ref_com = pinocchio_zmp(result.robot.model, motion.posture.q, motion.v, motion.a)
        np.testing.assert_allclose(motion.zmp, ref_zmp, rtol=0, atol=1e-9)
        np.testing.assert_allclose(motion.com, ref_com, rtol=0, atol=1e-12)


def test_validation_kinematics_match_pinocchio():
    from hwpg_cli.robot.multibody import MultibodyRobot
    from hwpg_cli.robot.robot_file import SIDES
    from hwpg_cli.validation.context import Kinematics

    robot = MultibodyRobot(load_robot_spec("talos"))
    model = robot.model
    q, _, _ = random_motion(model, 50, seed=6, still=model.names[20:])  # some joints still: welded
    kin = Kinematics.compute(robot, q)
    data = model.createData()
    for k in range(q.shape[0]):
        pin.framesForwardKinematics(model, data, q[k])
        for s in SIDES:
            sole = data.oMf[robot.legs[s].sole_frame_id]
            np.testing.assert_allclose(kin.sole_position[s][k], sole.translation, atol=1e-12)
            np.testing.assert_allclose(kin.sole_rotation[s][k], sole.rotation, atol=1e-12)
            parent = data.oMi[kin.parent_joint[s]]
            np.testing.assert_allclose(kin.parent_position[s][k], parent.translation, atol=1e-12)
            np.testing.assert_allclose(kin.parent_rotation[s][k], parent.rotation, atol=1e-12)


def branching_model():
    """A free flyer with two hips, each with two children of various kinds, and grandchildren:
    joints of one group with the same parent (summed with add.at), parents not consecutive in
    their group (gathered), prismatic and unbounded joints, axes off x, y and z, turned placements."""
    rng = np.random.default_rng(7)
    model = pin.Model()

    def add(parent, joint, name):
        turned = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.2, size=3))
        placement = turned if parent else pin.SE3.Identity()  # the root at the world origin
        jid = model.addJoint(parent, joint, placement, name)
        inertia = pin.Inertia(float(rng.uniform(0.5, 3.0)), rng.normal(scale=0.1, size=3),
                              np.diag(rng.uniform(0.01, 0.1, size=3)))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        return jid

    root = add(0, pin.JointModelFreeFlyer(), "root")
    hips = [add(root, pin.JointModelRY(), "hip_l"), add(root, pin.JointModelRevoluteUnaligned(0.6, 0.0, 0.8), "hip_r")]
    k11 = add(hips[0], pin.JointModelRX(), "k11")
    add(hips[0], pin.JointModelPrismaticUnaligned(0.0, 0.6, -0.8), "slide")
    add(hips[1], pin.JointModelRUBZ(), "wheel")
    k22 = add(hips[1], pin.JointModelRevoluteUnaligned(-0.48, 0.6, 0.64), "k22")
    add(k11, pin.JointModelRZ(), "toe_l")
    add(k22, pin.JointModelRY(), "toe_r")
    add(k22, pin.JointModelPZ(), "toe_slide")
    return model


def test_groups_of_branching_trees_match_pinocchio():
    from hwpg_cli.dynamics.local_tree import local_tree

    model = branching_model()
    groups = local_tree(kinematic_tree(model)).groups
    assert any(isinstance(g.slot, np.ndarray) and len(set(g.slot)) < len(g.slot) for g in groups)  # add.at
    assert any(isinstance(g.slot, np.ndarray) and len(set(g.slot)) == len(g.slot) for g in groups)  # gather
    assert {g.kind for g in groups} == {"free_flyer", "revolute", "prismatic"}
    q, v, a = random_motion(model, 100, seed=8)
    zmp, com = multibody_zmp(model, None, q, v, a)
    ref_zmp, ref_com = pinocchio_zmp(model, q, v, a)
    np.testing.assert_allclose(zmp, ref_zmp, rtol=0, atol=1e-9)
    np.testing.assert_allclose(com, ref_com, rtol=0, atol=1e-12)


def test_threads_keep_their_own_arrays():
    # the recursion's arrays are kept for the next call of the same thread: two threads running the
    # same model at once must not share them
    from concurrent.futures import ThreadPoolExecutor

    model = load_model(load_robot_spec("talos").urdf)
    motions = [random_motion(model, 20000, seed=9 + i) for i in range(2)]  # 7 chunks each
    alone = [multibody_zmp(model, None, *x)[0] for x in motions]
    with ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(lambda i: multibody_zmp(model, None, *motions[i % 2])[0], range(6)))
    for i, zmp in enumerate(runs):
        np.testing.assert_array_equal(zmp, alone[i % 2])


def test_the_stage_welds_the_joints_still_in_q_as_the_general_path_does():
    # differentiated_zmp finds the still joints in q alone (their differences are exactly 0)
    from hwpg_cli.dynamics.finite_differences import differentiate
    from hwpg_cli.dynamics.multibody_zmp import differentiated_zmp

    model = load_model(load_robot_spec("talos").urdf)
    rng = np.random.default_rng(10)
    step = np.zeros(model.nv)
    qs = [pin.neutral(model)]
    for _ in range(300):
        step[:18] = rng.normal(scale=0.005, size=18)  # the base and the legs move, the rest is still
        qs.append(pin.integrate(model, qs[-1], step))
    q = np.array(qs)
    q[:, 2] += 1.0
    v, a, zmp, com = differentiated_zmp(model, q, 0.005)
    v_ref, a_ref = differentiate(model, q, 0.005)
    np.testing.assert_array_equal(v, v_ref)
    np.testing.assert_array_equal(a, a_ref)
    general = multibody_zmp(model, None, q, v, a)
    np.testing.assert_array_equal(zmp, general[0])
    np.testing.assert_array_equal(com, general[1])
    np.testing.assert_allclose(zmp, pinocchio_zmp(model, q, v, a)[0], rtol=0, atol=1e-9)
