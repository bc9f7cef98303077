"""Finite differences on the configuration group and the multibody ZMP, against pinocchio and analytic cases."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from hwpg_cli.dynamics.finite_differences import configuration_differences, differentiate
from hwpg_cli.dynamics.multibody_zmp import GRAVITY, multibody_zmp
from hwpg_cli.robot.multibody import MultibodyRobot
from hwpg_cli.robot.robot_file import load_robot_spec


@pytest.fixture(scope="module")
def talos():
    return MultibodyRobot(load_robot_spec("talos"))


def test_differences_match_pinocchio(talos):
    rng = np.random.default_rng(1)
    model = talos.model
    qs = [talos.q_ref.copy()]
    for _ in range(30):
        step = rng.normal(scale=[0.01] * 3 + [0.02] * 3 + [0.01] * (model.nv - 6))
        if _ == 5:
            step[3:6] = 0.0  # exactly no rotation: the series branch
        qs.append(pin.integrate(model, qs[-1], step))
    q = np.array(qs)
    d = configuration_differences(q)
    ref = np.array([pin.difference(model, q[k], q[k + 1]) for k in range(len(q) - 1)])
    np.testing.assert_allclose(d, ref, atol=1e-12)


def test_constant_twist_has_constant_velocity_and_zero_acceleration(talos):
    model = talos.model
    v0 = np.zeros(model.nv)
    v0[:6] = [0.3, -0.1, 0.05, 0.2, -0.1, 0.4]  # a screw motion of the base
    v0[10] = 0.5
    T = 0.005
    q = np.array([pin.integrate(model, talos.q_ref, k * T * v0) for k in range(50)])
    v, a = differentiate(model, q, T)
    np.testing.assert_allclose(v, np.repeat(v0[None], 50, axis=0), atol=1e-9)
    np.testing.assert_allclose(a, 0.0, atol=1e-6)


def test_vertical_acceleration_keeps_the_zmp_below_the_com(talos):
    # accelerating the robot upward at g doubles f_z but makes no moment: the ZMP stays below the CoM
    model = talos.model
    q = talos.q_ref[None, :].copy()
    v = np.zeros((1, model.nv))
    a = np.zeros((1, model.nv))
    a[0, 2] = GRAVITY
    zmp, com = multibody_zmp(model, model.createData(), q, v, a)
    np.testing.assert_allclose(zmp[0], com[0, :2], atol=1e-12)


def test_zmp_of_a_horizontally_accelerated_rigid_robot_is_the_cart_table_zmp(talos):
    # translating the whole rigid robot with acceleration ax: ZMP_x = c_x - c_z ax / g (no angular momentum)
    model = talos.model
    q = talos.q_ref[None, :].copy()
    v = np.zeros((1, model.nv))
    a = np.zeros((1, model.nv))
    a[0, 0] = 0.7  # base frame is aligned with the world in the reference pose
    zmp, com = multibody_zmp(model, model.createData(), q, v, a)
    np.testing.assert_allclose(zmp[0, 0], com[0, 0] - com[0, 2] * 0.7 / GRAVITY, atol=1e-12)
    np.testing.assert_allclose(zmp[0, 1], com[0, 1], atol=1e-12)


@pytest.mark.parametrize("block", [1, 7, 2048])
def test_velocities_and_accelerations_are_the_central_differences_of_pinocchio(talos, block, monkeypatch):
    # the joints are differentiated a block of samples at a time: every block boundary must be seamless
    import hwpg_cli.dynamics.finite_differences as fd

    monkeypatch.setattr(fd, "_BLOCK", block)
    rng = np.random.default_rng(2)
    model = talos.model
    qs = [talos.q_ref.copy()]
    for _ in range(40):
        qs.append(pin.integrate(model, qs[-1], rng.normal(scale=0.01, size=model.nv)))
    q, T = np.array(qs), 0.005
    d = np.array([pin.difference(model, q[k], q[k + 1]) for k in range(len(q) - 1)])
    v, a = differentiate(model, q, T)
    np.testing.assert_allclose(v[1:-1], (d[1:] + d[:-1]) / (2 * T), rtol=0, atol=1e-10)
    np.testing.assert_allclose(a[1:-1], (d[1:] - d[:-1]) / T**2, rtol=0, atol=1e-7)
    np.testing.assert_allclose(v[[0, -1]], d[[0, -1]] / T, rtol=0, atol=1e-10)
    np.testing.assert_array_equal(a[[0, -1]], a[[1, -2]])
