"""Velocities and accelerations of a sampled configuration trajectory.

Differences are taken on the configuration Lie group, as pinocchio's
``difference``: the free flyer's by the SE(3) logarithm of the relative
placement (so its velocity is the twist in the waist frame, pinocchio's ``v``
convention), the joints' by subtraction. Vectorised over samples: the free
flyer's from its quaternions, component-major (a row of N samples per
component). Interior samples use central differences; the first and last
samples one-sided ones (no constant padding: that puts a spurious acceleration
spike at the end of a motion not fully at rest).
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.dynamics.momentum import cross

#: below this rotation angle [rad] between samples, the series of the SE(3) logarithm
_SERIES = 1e-3


def _rotate_back(quat: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Rᵀ x for unit quaternions ``quat`` (4, N) (x, y, z, w) and vectors x (3, N):
    x − 2w (u × x) + 2 u × (u × x), u the vector part."""
    u, w = quat[:3], quat[3]
    uxx = cross(u, x)
    return x + 2.0 * (cross(u, uxx) - w * uxx)


def root_log(quat: np.ndarray, position: np.ndarray) -> np.ndarray:
    """log6 of the relative placements of consecutive samples, (4, N) unit quaternions and (3, N)
    positions [m] → (6, N − 1) twists [linear, angular] in the frame of the earlier sample."""
    q0, q1 = quat[:, :-1], quat[:, 1:]
    u0, w0, u1, w1 = q0[:3], q0[3], q1[:3], q1[3]
    # the relative rotation conj(q0) ⊗ q1, its scalar part made >= 0 (q and −q are one rotation)
    u = w0 * u1 - w1 * u0 - cross(u0, u1)
    w = w0 * w1 + u0[0] * u1[0] + u0[1] * u1[1] + u0[2] * u1[2]
    sign = np.where(w < 0.0, -1.0, 1.0)
    u *= sign
    w *= sign
    s = np.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2])  # sin(θ/2)
    half = np.arctan2(s, w)                                   # θ/2
    tiny = s < 1e-12
    omega = u * np.where(tiny, 2.0 / w, 2.0 * half / np.where(tiny, 1.0, s))
    # V⁻¹ = I − ½[ω]× + c [ω]×², c = (1 − (θ/2) cot(θ/2)) / θ², with its series near 0
    theta2 = 4.0 * half * half
    series = half < 0.5 * _SERIES
    c = np.where(series, 1.0 / 12.0 + theta2 / 720.0,
                 (1.0 - half * w / np.where(series, 1.0, s)) / np.where(series, 1.0, theta2))
    p = _rotate_back(q0, position[:, 1:] - position[:, :-1])
    wxp = cross(omega, p)
    out = np.empty((6, p.shape[1]))
    out[:3] = p - 0.5 * wxp + c * cross(omega, wxp)
    out[3:] = omega
    return out


def _root_rows(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The free flyer's unit quaternions (4, N) and positions (3, N) of ``q`` (N, nq)."""
    rows = np.ascontiguousarray(q[:, :7].T)
    quat = rows[3:7]
    quat /= np.sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3])
    return quat, rows[:3]


def configuration_differences(q: np.ndarray) -> np.ndarray:
    """d[k] = q[k+1] ⊖ q[k] for a free-flyer robot: (N−1, nv)."""
    out = np.empty((q.shape[0] - 1, q.shape[1] - 1))
    out[:, :6] = root_log(*_root_rows(q)).T
    np.subtract(q[1:, 7:], q[:-1, 7:], out=out[:, 6:])
    return out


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
    v, a = np.empty((2, n, nv))  # one block: numpy asks huge pages for >= 4 MB (fresh pages are dear)
    _central(root_log(*_root_rows(q)).T, v[:, :6], a[:, :6], period)
    for s in range(0, n - 2, _BLOCK):  # the joints' a block at a time (no (N, nv) temporary): rows s+1 … e−2
        e = min(n, s + _BLOCK + 2)
        _central(q[s + 1:e, 7:] - q[s:e - 1, 7:], v[s:e, 6:], a[s:e, 6:], period, first=s == 0, last=e == n)
    return v, a


#: samples per block of the joints' differences
_BLOCK = 2048


def _central(d: np.ndarray, v: np.ndarray, a: np.ndarray, period: float, first: bool = True,
             last: bool = True) -> None:
    """Fill the rows of v and a between the m differences d (m + 1 rows) in place: (d[k] + d[k−1]) / 2T
    and (d[k] − d[k−1]) / T²; the first and last rows, one-sided, at the motion's ends only."""
    np.add(d[1:], d[:-1], out=v[1:-1])
    v[1:-1] /= 2 * period
    np.subtract(d[1:], d[:-1], out=a[1:-1])
    a[1:-1] /= period**2
    if first:
        np.divide(d[0], period, out=v[0])
        a[0] = a[1]
    if last:
        np.divide(d[-1], period, out=v[-1])
        a[-1] = a[-2]
