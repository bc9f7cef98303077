"""Velocities and accelerations of a sampled configuration trajectory.

Differences are taken on the configuration Lie group (pinocchio's
``difference``), so the free flyer's velocity is its twist in the waist frame,
as pinocchio's ``v`` convention wants. Interior samples use central differences;
the first and last samples use one-sided ones (no constant padding: that puts a
spurious acceleration spike at the end of a motion not fully at rest).
"""

from __future__ import annotations

import numpy as np


def differentiate(model, q: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(v, a)`` of the configurations ``q`` (N × nq) sampled every ``period`` [s].

    Returns:
        v: (N, nv) [m/s, rad/s]; a: (N, nv) [m/s², rad/s²].
    """
    import pinocchio as pin

    n = q.shape[0]
    nv = model.nv
    if n < 3:
        return np.zeros((n, nv)), np.zeros((n, nv))
    # d[k] = q[k+1] ⊖ q[k]: the free flyer by the SE(3) log, the joints by subtraction.
    d = np.empty((n - 1, nv))
    d[:, 6:] = q[1:, 7:] - q[:-1, 7:]
    diff = pin.difference
    q7 = np.zeros(model.nq)
    q7b = np.zeros(model.nq)
    for k in range(n - 1):
        q7[:7] = q[k, :7]
        q7b[:7] = q[k + 1, :7]
        d[k, :6] = diff(model, q7, q7b)[:6]
    v = np.empty((n, nv))
    v[1:-1] = (d[1:] + d[:-1]) / (2 * period)
    v[0] = d[0] / period
    v[-1] = d[-1] / period
    a = np.empty((n, nv))
    a[1:-1] = (d[1:] - d[:-1]) / period**2
    a[0] = a[1]
    a[-1] = a[-2]
    return v, a
