r"""The ZMP of a whole-body motion on flat ground (z = 0).

From the rate of the centroidal momentum :math:`\dot h = [\dot p; \dot L]` at
the CoM :math:`c`: :math:`f = \dot p + m g e_z`, :math:`n = c \times f + \dot L`,
:math:`ZMP_x = -n_y / f_z`, :math:`ZMP_y = n_x / f_z`.

The rate of the momentum comes from the batched recursion of ``momentum.py`` (no
loop over samples); it equals pinocchio's ``computeCentroidalMomentumTimeVariation``
to rounding (tests/test_dynamics.py).
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.core.physics import GRAVITY
from hwpg_cli.dynamics.finite_differences import differentiate
from hwpg_cli.dynamics.momentum import momentum_rate
from hwpg_cli.dynamics.tree import KinematicTree, frozen, kinematic_tree


def multibody_zmp(model, data, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                  gravity: float = GRAVITY) -> tuple[np.ndarray, np.ndarray]:
    """ZMP and CoM of every sample.

    Args:
        model: the pinocchio model (free-flyer root); ``data`` is unused (kept for callers).
        q, v, a: (N, nq), (N, nv), (N, nv) trajectory.

    Returns:
        zmp (N, 2) [m] in the world; com (N, 3) [m].
    """
    q, v, a = (np.asarray(x, dtype=float) for x in (q, v, a))
    return _zmp(frozen(kinematic_tree(model), q, v, a), q, v, a, gravity)


def differentiated_zmp(model, q: np.ndarray, period: float, gravity: float = GRAVITY
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """v, a (finite differences of q sampled every ``period`` [s]), ZMP and CoM of every sample:
    :func:`multibody_zmp` of them, the still joints found in q alone (their differences are 0)."""
    q = np.asarray(q, dtype=float)
    v, a = differentiate(model, q, period)
    return (v, a, *_zmp(frozen(kinematic_tree(model), q), q, v, a, gravity))


def _zmp(tree: KinematicTree, q: np.ndarray, v: np.ndarray, a: np.ndarray, gravity: float
         ) -> tuple[np.ndarray, np.ndarray]:
    rate = momentum_rate(tree, q, v, a)
    weight = tree.mass * gravity
    fz = rate.force[:, 2] + weight
    # moment about the origin of the inertial forces and of gravity (acting at the CoM): c × (0, 0, m g)
    nx = rate.torque[:, 0] + rate.com[:, 1] * weight
    ny = rate.torque[:, 1] - rate.com[:, 0] * weight
    zmp = np.empty((q.shape[0], 2))
    np.divide(ny, fz, out=zmp[:, 0])
    np.negative(zmp[:, 0], out=zmp[:, 0])
    np.divide(nx, fz, out=zmp[:, 1])
    return zmp, rate.com
