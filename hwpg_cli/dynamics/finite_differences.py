"""Velocities and accelerations of a sampled configuration trajectory.

Differences are taken on the configuration Lie group, as pinocchio's
``difference``: the free flyer's by the SE(3) logarithm of the relative
placement (so its velocity is the twist in the waist frame, pinocchio's ``v``
convention), the joints' by subtraction. Vectorised over samples. Interior
samples use central differences; the first and last samples one-sided ones
(no constant padding: that puts a spurious acceleration spike at the end of a
motion not fully at rest).
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.dynamics.batched import quat_to_rotation


def se3_log(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """log6 of placements (R (N,3,3), p (N,3)) → (N, 6) twists [linear, angular]."""
    cos = np.clip((np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    theta = np.arccos(cos)
    skew = np.stack((R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]), axis=1)
    small = theta < 1e-6
    sin = np.sin(theta)
    # θ / (2 sin θ), with its series near 0 (rotations between samples are tiny)
    k = np.where(small, 0.5 + theta**2 / 12.0, theta / (2.0 * np.where(small, 1.0, sin)))
    w = skew * k[:, None]
    # V⁻¹ = I − ½[w]× + c [w]×², c = (1 − θ sinθ / (2(1 − cosθ))) / θ²
    c = np.where(small, 1.0 / 12.0 + theta**2 / 720.0,
                 (1.0 - theta * sin / (2.0 * np.where(small, 1.0, 1.0 - cos))) / np.where(small, 1.0, theta**2))
    wxp = np.cross(w, p)
    v = p - 0.5 * wxp + c[:, None] * np.cross(w, wxp)
    return np.hstack((v, w))


def configuration_differences(q: np.ndarray) -> np.ndarray:
    """d[k] = q[k+1] ⊖ q[k] for a free-flyer robot: (N−1, nv)."""
    R = np.moveaxis(quat_to_rotation(q[:, 3:7].T), 2, 0)
    R0t = np.swapaxes(R[:-1], 1, 2)
    Rrel = R0t @ R[1:]
    prel = np.einsum("nij,nj->ni", R0t, q[1:, :3] - q[:-1, :3])
    return np.hstack((se3_log(Rrel, prel), q[1:, 7:] - q[:-1, 7:]))


def differentiate(model, q: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(v, a)`` of the configurations ``q`` (N × nq) sampled every ``period`` [s].

    Args:
        model: the pinocchio model (free-flyer root); only its sizes are used.

    Returns:
        v: (N, nv) [m/s, rad/s]; a: (N, nv) [m/s², rad/s²].
    """
    n, nv = q.shape[0], model.nv
    if n < 3:
        return np.zeros((n, nv)), np.zeros((n, nv))
    d = configuration_differences(q)
    v = np.empty((n, nv))
    v[1:-1] = (d[1:] + d[:-1]) / (2 * period)
    v[0] = d[0] / period
    v[-1] = d[-1] / period
    a = np.empty((n, nv))
    a[1:-1] = (d[1:] - d[:-1]) / period**2
    a[0] = a[1]
    a[-1] = a[-2]
    return v, a
