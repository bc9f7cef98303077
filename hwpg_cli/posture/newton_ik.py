"""Damped-Newton (Levenberg-Marquardt) inverse kinematics of one leg on pinocchio.

The fallback when the leg's axes do not allow the closed form of ``leg_ik``: it works for
any chain, moves only the given joints (the base and the other limbs stay as in ``q``) and
is warm-started by passing the previous sample's configuration.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True, eq=False)
class NewtonIKResult:
    q: np.ndarray  # (nq,) full configuration with the leg joints solved
    residual: float  # norm of log6(oMf^-1 * target) at q [m, rad mixed]
    converged: bool  # residual <= tol
    iterations: int  # Newton steps taken


def solve_leg_ik_newton(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    joint_ids_or_names: Sequence[int | str],
    sole_frame_id: int,
    target: pin.SE3,
    tol: float = 1e-10,
    max_iter: int = 50,
    damping: float = 1e-8,
) -> NewtonIKResult:
    """Move the leg joints of ``q`` until frame ``sole_frame_id`` is at ``target`` (world).

    The error is e = log6(oMf^-1 * target) (local frame); its Jacobian is
    -Jlog6(target^-1 * oMf) @ J_local, which makes the convergence quadratic.  The step
    solves (J^T J + damping I) dq = -J^T e on the leg's velocity columns only.
    """
    ids = [model.getJointId(j) if isinstance(j, str) else int(j) for j in joint_ids_or_names]
    cols = np.concatenate([np.arange(model.joints[j].nv) + model.joints[j].idx_v for j in ids])
    q = np.array(q, dtype=float)
    v = np.zeros(model.nv)
    eye = damping * np.eye(cols.size)
    residual, it = np.inf, 0
    for it in range(max_iter + 1):
        pin.computeJointJacobians(model, data, q)  # also runs the forward kinematics
        oMf = pin.updateFramePlacement(model, data, sole_frame_id)
        err_m = oMf.actInv(target)
        err = pin.log6(err_m).vector
        residual = float(np.linalg.norm(err))
        if residual <= tol or it == max_iter:
            break
        jac = pin.getFrameJacobian(model, data, sole_frame_id, pin.LOCAL)[:, cols]
        jac = -pin.Jlog6(err_m.inverse()) @ jac
        v[cols] = np.linalg.solve(jac.T @ jac + eye, -jac.T @ err)
        q = pin.integrate(model, q, v)
    return NewtonIKResult(q=q, residual=residual, converged=residual <= tol, iterations=it)
