r"""The ZMP of a whole-body motion on flat ground (z = 0).

From the rate of the centroidal momentum :math:`\dot h = [\dot p; \dot L]` at
the CoM :math:`c`: :math:`f = \dot p + m g e_z`, :math:`n = c \times f + \dot L`,
:math:`ZMP_x = -n_y / f_z`, :math:`ZMP_y = n_x / f_z`.

``computeCentroidalMomentumTimeVariation`` runs its own forward kinematics, so
unlike ``rnea`` it cannot pick up a stale base placement (PITFALLS).
"""

from __future__ import annotations

import numpy as np

GRAVITY = 9.81  # [m/s²]


def multibody_zmp(model, data, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                  gravity: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """ZMP and CoM of every sample.

    Args:
        q, v, a: (N, nq), (N, nv), (N, nv) trajectory.

    Returns:
        zmp (N, 2) [m] in the world; com (N, 3) [m].
    """
    import pinocchio as pin

    n = q.shape[0]
    dh = np.empty((n, 6))
    com = np.empty((n, 3))
    ccmtv = pin.computeCentroidalMomentumTimeVariation
    for k in range(n):
        ccmtv(model, data, q[k], v[k], a[k])
        dh[k] = data.dhg.vector
        com[k] = data.com[0]
    mass = data.mass[0]
    f = dh[:, :3].copy()
    f[:, 2] += mass * gravity
    nmt = np.cross(com, f) + dh[:, 3:]
    zmp = np.column_stack((-nmt[:, 1] / f[:, 2], nmt[:, 0] / f[:, 2]))
    return zmp, com
