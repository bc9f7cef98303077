r"""The cart-table model (the linear inverted pendulum with the CoM jerk as input), in one place.

Per horizontal axis, state :math:`x = [c, \dot c, \ddot c]`, input the jerk :math:`u` held constant
over a step :math:`\Delta t`, ZMP :math:`p = c - h\,\ddot c` with :math:`h = z_c / g`:

.. math:: x_{k+1} = A x_k + B u_k, \qquad p_k = C x_k .

Kajita's preview control (:mod:`~hwpg_cli.com.preview`) and the PBW QPs
(:mod:`~hwpg_cli.com.pbw.formulation`, over the control and the QP periods) both build their
matrices here, and a PBW plan's jerks are integrated by :func:`integrate_jerk`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hwpg_cli.core.physics import GRAVITY


def zmp_row(h: float) -> np.ndarray:
    """C: the ZMP p = C x of a state x = [c, ċ, c̈] (h = z_c / g [s²])."""
    return np.array([1.0, 0.0, -h])


def discrete(dt: float, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A (3, 3), B (3,), C (3,) of the model over a step dt [s] with the jerk held (h = z_c / g [s²])."""
    A = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([dt**3 / 6, dt * dt / 2, dt])
    return A, B, zmp_row(h)


@dataclass(frozen=True)
class CartTable:
    """Discrete cart-table model.

    Attributes:
        period: sampling period T [s].
        com_height: z_c [m].
        gravity: g [m/s²].
    """

    period: float
    com_height: float
    gravity: float = GRAVITY

    @property
    def h(self) -> float:
        """z_c / g [s²]."""
        return self.com_height / self.gravity

    @property
    def A(self) -> np.ndarray:
        return discrete(self.period, self.h)[0]

    @property
    def B(self) -> np.ndarray:
        return discrete(self.period, self.h)[1]

    @property
    def C(self) -> np.ndarray:
        return zmp_row(self.h)


def integrate_jerk(T: float, r: int, x0: np.ndarray, jerks: np.ndarray) -> np.ndarray:
    """Exact states at every control sample of a jerk held over QP periods of r samples.

    The same recursion as x_{k+1} = A x_k + B u_k over T [s], written as three cumulative sums.

    Args:
        x0: (3, m) initial state [m, m/s, m/s²]; jerks: (M, m) [m/s³].

    Returns:
        (M·r, 3, m): row k is the state at (k+1)·T.
    """
    u = np.repeat(jerks, r, axis=0)
    a = x0[2] + T * np.cumsum(u, axis=0)
    a_prev = np.vstack((x0[2:3], a[:-1]))
    v = x0[1] + np.cumsum(T * a_prev + T * T / 2 * u, axis=0)
    v_prev = np.vstack((x0[1:2], v[:-1]))
    c = x0[0] + np.cumsum(T * v_prev + T * T / 2 * a_prev + T**3 / 6 * u, axis=0)
    return np.stack((c, v, a), axis=1)
