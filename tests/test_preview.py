"""Kajita's preview control against analytic truth."""

from __future__ import annotations

import numpy as np
import pytest

from hwpg_cli.com.cart_table import CartTable
from hwpg_cli.com.preview import preview_control, preview_gains

MODEL = CartTable(0.005, 0.8, 9.81)
NL = 320


def reference_loop(model, z, nl, x0, s0):
    """The law written sample by sample, as Kajita states it (an independent implementation)."""
    g = preview_gains(model, nl)
    A, B, C = model.A, model.B, model.C
    x, s = x0.copy(), s0
    out = []
    for k in range(z.shape[0] - nl):
        u = -g.Kx @ x + g.Ks * s + g.F @ z[k:k + nl]
        x = A @ x + B * u
        s += z[k] - C @ x
        out.append(x.copy())
    return np.array(out)


@pytest.mark.parametrize("tail", [800, 817, 1])  # whole blocks of samples, a partial last one, a very short walk
def test_block_simulation_equals_the_sample_by_sample_law(tail):
    rng = np.random.default_rng(3)
    z = np.concatenate((np.zeros(700), np.cumsum(rng.normal(scale=1e-3, size=900)), np.full(800, 0.1)))
    z = z[: len(z) - 800 + tail] if tail > NL else z[: NL + tail]
    x0 = np.array([0.01, 0.02, -0.1])
    fast = preview_control(MODEL, z[:, None], NL, x0=x0[:, None], integral0=np.array([0.3]))[:, :, 0]
    slow = reference_loop(MODEL, z, NL, x0, 0.3)
    np.testing.assert_allclose(fast, slow, atol=1e-11)


@pytest.mark.parametrize("p", [0.0, 0.137, -2.5])
def test_standing_on_a_constant_zmp_is_a_fixed_point(p):
    z = np.full((1000, 2), p)
    states = preview_control(MODEL, z, NL)
    np.testing.assert_allclose(states[:, 0], p, atol=1e-11)
    np.testing.assert_allclose(states[:, 1:], 0.0, atol=1e-10)


def test_step_of_the_reference_is_tracked_without_static_error():
    z = np.concatenate((np.zeros(800), np.full(1500, 0.1)))[:, None]
    states = preview_control(MODEL, z, NL)[:, :, 0]
    zmp = states[:, 0] - MODEL.com_height / MODEL.gravity * states[:, 2]
    # the integral action removes the static error; the CoM ends above the ZMP at rest
    assert zmp[-1] == pytest.approx(0.1, abs=1e-6)
    assert states[-1, 0] == pytest.approx(0.1, abs=1e-6)
    assert abs(states[-1, 1]) < 1e-6
    # and the preview starts moving the CoM before the step, never overshooting by much
    assert states[700, 0] > 1e-3
    assert states[:, 0].max() < 0.1 + 1e-3


def test_cart_table_zmp_tracks_a_smooth_reference():
    t = np.arange(3000) * MODEL.period
    z = (0.05 * np.sin(np.pi * (t - 4) / 3) ** 2 * (t > 4) * (t < 10))[:, None]  # smooth: C¹ everywhere
    states = preview_control(MODEL, z, NL)[:, :, 0]
    zmp = states[:, 0] - MODEL.com_height / MODEL.gravity * states[:, 2]
    assert np.abs(zmp - z[: zmp.shape[0], 0]).max() < 2e-3


@pytest.mark.parametrize("period", [0.001, 0.005, 0.01, 0.02])
@pytest.mark.parametrize("zc", [0.3, 0.814, 1.2])
@pytest.mark.parametrize(("q", "r"), [(1.0, 1e-6), (10.0, 1e-4)])
def test_the_riccati_solution_is_scipys(period, zc, q, r):
    """The doubling DARE against scipy's solve_discrete_are on the preview's augmented system (the
    gains of every plan come from it), and its residual."""
    import scipy.linalg

    from hwpg_cli.com.preview import solve_dare

    m = CartTable(period, zc, 9.81)
    A = np.zeros((4, 4))
    A[0, 0], A[0, 1:], A[1:, 1:] = 1.0, m.C @ m.A, m.A
    B = np.concatenate(([m.C @ m.B], m.B))[:, None]
    Q = np.zeros((4, 4))
    Q[0, 0] = q
    P = solve_dare(A, B, Q, r)
    ref = scipy.linalg.solve_discrete_are(A, B, Q, np.array([[r]]))
    assert np.linalg.norm(P - ref) <= 1e-9 * np.linalg.norm(ref)
    residual = A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(r + B.T @ P @ B, B.T @ P @ A) + Q - P
    assert np.linalg.norm(residual) <= 1e-10 * np.linalg.norm(P)


def test_an_unstabilisable_riccati_equation_is_an_error():
    from hwpg_cli.com.preview import solve_dare

    # an unstable mode the input cannot reach and the weight sees: no stabilising solution
    A, B, Q = np.diag([2.0, 0.5]), np.array([[0.0], [1.0]]), np.eye(2)
    with pytest.raises(ArithmeticError):
        solve_dare(A, B, Q, 1.0)
