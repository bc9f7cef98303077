r"""Kajita's preview control of the cart-table model (Kajita 2003, Katayama's integral form).

Cart-table model at height :math:`z_c`: state :math:`x = [c, \dot c, \ddot c]`
per horizontal axis, input the jerk :math:`u`,

.. math:: x_{k+1} = A x_k + B u_k, \quad p_k = C x_k = c_k - \frac{z_c}{g}\ddot c_k .

The law, with :math:`F_0 = K_s`,

.. math:: u_k = -K_x x_k + K_s \sum_{i<k} (z_i - C x_{i+1}) + \sum_{j<N_L} F_j z_{k+j},

has its gains from the discrete algebraic Riccati equation of the system
augmented with the ZMP-error integral (weights Q on the integral, R on jerk).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from hwpg_cli.com.cart_table import CartTable
from hwpg_cli.core.physics import GRAVITY

__all__ = ["GRAVITY", "CartTable", "PreviewGains", "preview_control", "preview_gains", "rest_integral"]


@dataclass(frozen=True, eq=False)  # eq=False: numpy fields, hashed by identity (cached per model)
class PreviewGains:
    """Gains of the preview law.

    Attributes:
        Kx: state feedback (3,).
        Ks: integral gain.
        F: preview gains (NL,), ``F[0] == Ks``.
    """

    Kx: np.ndarray
    Ks: float
    F: np.ndarray


def solve_dare(A: np.ndarray, B: np.ndarray, Q: np.ndarray, r: float, tol: float = 1e-14,
               max_iter: int = 64) -> np.ndarray:
    r"""The stabilising solution P of the discrete algebraic Riccati equation of one input,
    :math:`P = A^T P A - A^T P B (r + B^T P B)^{-1} B^T P A + Q`, by structure-preserving doubling.

    :math:`G_0 = B r^{-1} B^T`, :math:`H_0 = Q`, :math:`W_k = I + G_k H_k`;
    :math:`A_{k+1} = A_k W_k^{-1} A_k`, :math:`G_{k+1} = G_k + A_k W_k^{-1} G_k A_k^T`,
    :math:`H_{k+1} = H_k + A_k^T H_k W_k^{-1} A_k \to P` quadratically (Chu, Fan & Lin 2005).
    numpy only: scipy.linalg, whose import costs a plan ~0.2 s of CPU, is not needed for a 4 × 4
    equation; tests/test_preview.py checks it against scipy's ``solve_discrete_are``.

    Raises:
        ArithmeticError: no stabilising solution (the doubling diverges or does not converge in
            ``max_iter`` steps).
    """
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging H is detected below, not warned of
        return _doubling(A, B, Q, r, tol, max_iter)


def _doubling(A: np.ndarray, B: np.ndarray, Q: np.ndarray, r: float, tol: float, max_iter: int) -> np.ndarray:
    eye = np.eye(A.shape[0])
    a, g, h = A.copy(), (B @ B.T) / r, Q.copy()
    for _ in range(max_iter):
        w = eye + g @ h
        wa, wg = np.linalg.solve(w, a), np.linalg.solve(w, g)
        h_next = h + a.T @ h @ wa
        g, a = g + a @ wg @ a.T, a @ wa
        if not np.isfinite(h_next).all():  # an unstable mode the input cannot reach: H diverges
            break
        if np.abs(h_next - h).max() <= tol * np.abs(h_next).max():
            return 0.5 * (h_next + h_next.T)
        h = h_next
    raise ArithmeticError("the preview's Riccati equation has no stabilising solution (the doubling did not converge)")


@functools.lru_cache(maxsize=16)
def preview_gains(model: CartTable, preview_samples: int, q: float = 1.0, r: float = 1e-6) -> PreviewGains:
    """Solve the DARE of the integral-augmented system and derive the preview gains.

    Args:
        model: the cart-table model.
        preview_samples: N_L, preview window length in samples.
        q: weight of the ZMP-error integral.
        r: weight of the jerk.
    """
    A, B, C = model.A, model.B, model.C
    # Augmented state [e, Δx]: e_{k+1} = e_k + C A Δx_k + C B Δu_k (Katayama).
    At = np.zeros((4, 4))
    At[0, 0] = 1.0
    At[0, 1:] = C @ A
    At[1:, 1:] = A
    Bt = np.concatenate(([C @ B], B))[:, None]
    Qt = np.zeros((4, 4))
    Qt[0, 0] = q
    P = solve_dare(At, Bt, Qt, r)
    denom = r + float((Bt.T @ P @ Bt)[0, 0])
    K = (Bt.T @ P @ At).ravel() / denom
    Ks, Kx = K[0], K[1:]
    Ac = At - Bt @ K[None, :]
    # Preview gains: G_d(1) = -Ks, G_d(j) = (R + B'PB)^-1 B' X_{j-1}, X_j = Ac' X_{j-1}.
    F = np.empty(preview_samples)
    F[0] = Ks
    X = -Ac.T @ P[:, 0]
    for j in range(1, preview_samples):
        F[j] = -float(Bt[:, 0] @ X) / denom
        X = Ac.T @ X
    return PreviewGains(Kx=Kx, Ks=float(Ks), F=F)


def rest_integral(model: CartTable, gains: PreviewGains, zmp: np.ndarray) -> np.ndarray:
    """The error integral at which the law is at rest with the CoM standing on ``zmp``.

    The integral form is not at rest at a non-zero constant ZMP (Kx₀ ≠ ΣF): with
    this initial integral, standing still on ``zmp`` is a fixed point.
    """
    return (gains.Kx[0] - gains.F.sum()) * np.asarray(zmp, dtype=float) / gains.Ks


def preview_control(model: CartTable, zmp_ref: np.ndarray, preview_samples: int, x0: np.ndarray | None = None,
                    integral0: np.ndarray | None = None, gains: PreviewGains | None = None) -> np.ndarray:
    """Run the preview law over a whole ZMP reference, all axes at once.

    Args:
        model: cart-table model.
        zmp_ref: (N + N_L, m) reference [m]; the last N_L rows are only previewed.
        preview_samples: N_L.
        x0: (3, m) initial state [m, m/s, m/s²]; default: at rest on ``zmp_ref[0]``.
        integral0: (m,) initial error integral; default: the rest value on ``zmp_ref[0]``
            (:func:`rest_integral`), which is 0 when the reference starts at the origin.
        gains: precomputed gains.

    Returns:
        (N, 3, m) states: row k is the state x_{k+1} that tracks ``zmp_ref[k]``.
    """
    z = np.asarray(zmp_ref, dtype=float)
    if z.ndim == 1:
        z = z[:, None]
    g = gains or preview_gains(model, preview_samples)
    NL = preview_samples
    n = z.shape[0] - NL
    if n <= 0:
        raise ValueError("the ZMP reference is shorter than the preview window")
    m = z.shape[1]
    if x0 is None:
        x = np.zeros((3, m))
        x[0] = z[0]
    else:
        x = np.array(x0, dtype=float).reshape(3, m)
    s = rest_integral(model, g, z[0]) if integral0 is None else np.array(integral0, dtype=float).reshape(m)
    # Preview term for every sample at once: w_k = Σ_j F_j z_{k+j}.
    w = np.lib.stride_tricks.sliding_window_view(z, NL, axis=0)[:n] @ g.F  # (n, m)
    X = np.vstack((x, s[None, :]))  # closed-loop state [x; s] (4, m)
    out = _closed_loop(model, g).run(X, w, z[:n])
    return out


class _ClosedLoop:
    r"""The law and the model as one LTI system, simulated by blocks of samples.

    With :math:`X = [x; s]` and input :math:`u_k = [w_k, z_k]`,
    :math:`X_{k+1} = \Phi X_k + \Gamma u_k`. Over a block of ``m`` samples,
    :math:`X_{k_0+i} = \Phi^i X_{k_0} + \sum_{j<i} \Phi^{i-1-j}\Gamma u_{k_0+j}`:
    The inputs' part of every block is one matrix product for the whole walk; a 4 × 4 step per
    block carries the state from block to block, instead of a Python step per sample.
    """

    BLOCK = 32

    def __init__(self, model: CartTable, g: PreviewGains):
        A, B, C = model.A, model.B, model.C
        M = A - np.outer(B, g.Kx)
        phi = np.zeros((4, 4))
        phi[:3, :3] = M
        phi[:3, 3] = B * g.Ks
        phi[3, :3] = -C @ M
        phi[3, 3] = 1.0 - (C @ B) * g.Ks
        gamma = np.zeros((4, 2))
        gamma[:3, 0] = B
        gamma[3, 0] = -(C @ B)
        gamma[3, 1] = 1.0
        m = self.BLOCK
        powers = [np.eye(4)]
        for _ in range(m):
            powers.append(phi @ powers[-1])
        self.P = np.vstack(powers[1:])  # (4m, 4): Φ^1 … Φ^m
        # Block (i, j) of T is Φ^(i-1-j) Γ below the diagonal: a block-Toeplitz matrix.
        H = np.stack([powers[k] @ gamma for k in range(m)])  # (m, 4, 2)
        lag = np.arange(m)[:, None] - np.arange(m)[None, :]  # i' - j with i' = i - 1
        blocks = np.where((lag >= 0)[:, :, None, None], H[np.clip(lag, 0, m - 1)], 0.0)  # (m, m, 4, 2)
        self.T = blocks.transpose(0, 2, 1, 3).reshape(4 * m, 2 * m)

    def run(self, X: np.ndarray, w: np.ndarray, z: np.ndarray) -> np.ndarray:
        """States x_{k+1} (n, 3, axes) from X_0 (4, axes) and inputs w, z (n, axes)."""
        n, axes = w.shape
        m = self.BLOCK
        blocks = -(-n // m)
        u = np.zeros((blocks * m, 2, axes))  # zero inputs past the end change no earlier state
        u[:n, 0], u[:n, 1] = w, z
        # every block's response from rest in one product (the inputs do not depend on the states)
        forced = self.T @ u.reshape(blocks, 2 * m, axes).transpose(1, 0, 2).reshape(2 * m, blocks * axes)
        forced = forced.reshape(4 * m, blocks, axes)
        starts = np.empty((4, blocks, axes))
        step, last = self.P[-4:], forced[-4:]  # Φ^m, and the forced response at each block's end
        for b in range(blocks):  # one 4 x 4 product per block of m samples
            starts[:, b] = X
            X = step @ X + last[:, b]
        states = (self.P @ starts.reshape(4, blocks * axes)).reshape(4 * m, blocks, axes) + forced
        out = states.reshape(m, 4, blocks, axes).transpose(2, 0, 1, 3).reshape(blocks * m, 4, axes)
        return out[:n, :3]


@functools.lru_cache(maxsize=16)
def _closed_loop(model: CartTable, g: PreviewGains) -> _ClosedLoop:
    return _ClosedLoop(model, g)
