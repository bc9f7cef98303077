"""One horizon QP written plainly, the generic receding back-ends (through qpsolvers) and eq. 18.

:func:`coupled_qp` is the horizon QP of :mod:`~hwpg_cli.com.pbw.receding_daqp` written as a generic
dense QP (x and y together, every polygon edge a row, rebuilt for every QP): the comparison back-ends
solve it through ``qpsolvers.solve_qp``, and the infeasibility search bisects on it.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.linalg

from hwpg_cli.com.pbw.formulation import eq18_law, z_form
from hwpg_cli.com.pbw.walk import BIG, PRIMAL_TOL, SolveStats, Walk, rejected
from hwpg_cli.errors import HwpgError, PlanRejected

QP = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def receding_infeasible(walk: Walk, k: int, x: np.ndarray) -> PlanRejected:
    """The rejection of horizon QP k: the first sample from which the constraints cannot hold."""
    sample = first_infeasible_sample(walk, k, x)
    if sample is None:
        return rejected(walk, k * walk.pred.Tqp, walk.M * walk.pred.r - 1,
                        "the CoM cannot come to rest at the end of the plan")
    return rejected(walk, k * walk.pred.Tqp, sample)


def coupled_qp(walk: Walk, k: int, x: np.ndarray, upto: int | None = None, rest: bool = True) -> QP:
    """The horizon QP of QP period k in the Z form, x and y together, every polygon edge as a row.

    The same QP as :class:`~hwpg_cli.com.pbw.receding_daqp.DaqpReceding` solves, written plainly (for the
    generic back-ends and the infeasibility search). Returns (H, f, G, hi, Aeq, beq):
    min ½zᵀHz + fᵀz s.t. G z ≤ hi, Aeq z = beq.
    ``upto``: only the first ``upto`` QP samples are constrained; ``rest``: with the rest condition.
    """
    p, N, r, M = walk.pred, walk.pred.N, walk.pred.r, walk.M
    alpha, beta = walk.criterion.weights
    zf = z_form(p, alpha, beta)
    H = scipy.linalg.block_diag(zf.H, zf.H)
    ref = walk.node_ref(k, N)
    f = np.concatenate([zf.F @ x[:, a] - beta * ref[:, a] for a in range(2)])
    n_nodes = N if upto is None else upto
    fine_rows = np.arange(n_nodes * r) if walk.every_sample else np.arange(n_nodes) * r + r - 1
    samples = k * r + fine_rows
    polys = walk.polygons
    pi = polys.extended(int(samples.max()) + 1 if samples.size else 1)[samples]
    E = max(q.normals.shape[0] for q in polys.polygons)
    nrm = np.zeros((len(polys.polygons), E, 2))
    off = np.full((len(polys.polygons), E), np.inf)
    for i, q in enumerate(polys.polygons):
        nrm[i, : q.normals.shape[0]], off[i, : q.offsets.shape[0]] = q.normals, q.offsets
    n_r, b_r = nrm[pi], off[pi]  # (R, E, 2), (R, E)
    Mf, ex = zf.Mf[fine_rows], zf.Ef[fine_rows] @ x  # (R, N), (R, 2)
    G = np.concatenate((n_r[:, :, :1] * Mf[:, None, :], n_r[:, :, 1:] * Mf[:, None, :]), axis=2)
    hi = b_r - np.einsum("red,rd->re", n_r, ex)
    keep = np.isfinite(b_r).ravel()
    G, hi = G.reshape(-1, 2 * N)[keep], hi.ravel()[keep]
    Aeq, beq = np.zeros((0, 2 * N)), np.zeros(0)
    if rest and walk.criterion.constrained and k >= M - N:
        jj = M - k - 1
        Z = np.zeros(N)
        Aeq = np.array([np.concatenate((zf.Mv[jj], Z)), np.concatenate((zf.Ma[jj], Z)),
                        np.concatenate((Z, zf.Mv[jj])), np.concatenate((Z, zf.Ma[jj]))])
        beq = -np.array([zf.Ev[jj] @ x[:, 0], zf.Ea[jj] @ x[:, 0], zf.Ev[jj] @ x[:, 1], zf.Ea[jj] @ x[:, 1]])
    return H, f, G, hi, Aeq, beq


def _feasible(walk: Walk, k: int, x: np.ndarray, upto: int, rest: bool) -> bool:
    import daqp

    H, f, G, hi, Aeq, beq = coupled_qp(walk, k, x, upto, rest)
    A = np.vstack((G, Aeq))
    bu = np.concatenate((hi, beq))
    bl = np.concatenate((np.full(hi.size, -BIG), beq))
    sense = np.concatenate((np.zeros(hi.size, dtype=np.int32), np.full(beq.size, 5, dtype=np.int32)))
    _, _, flag, _ = daqp.solve(H, f, A, bu, bl, sense, primal_tol=PRIMAL_TOL)
    return flag >= 0


def first_infeasible_sample(walk: Walk, k: int, x: np.ndarray) -> int | None:
    """The first control sample (of the walk) whose constraint makes QP k infeasible, or None when
    only the rest condition at the end of the plan does (bisection on the constrained QP samples)."""
    N, r = walk.pred.N, walk.pred.r
    if _feasible(walk, k, x, N, False):
        return None
    if not _feasible(walk, k, x, 0, False):
        return k * r
    lo, hi = 0, N  # feasible with lo QP samples constrained, infeasible with hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _feasible(walk, k, x, mid, False):
            lo = mid
        else:
            hi = mid
    return k * r + hi * r - 1


def generic_receding(name: str, solver: str, warm: bool = True,
                     **options: Any) -> Callable[[Walk], tuple[np.ndarray, SolveStats]]:
    """The receding horizon with every QP given to ``qpsolvers.solve_qp(..., solver=solver)``, warm started
    (``warm``) from the previous QP's answer where the solver takes one (a comparison: it rebuilds every QP)."""
    def run(walk: Walk) -> tuple[np.ndarray, SolveStats]:
        import qpsolvers

        p, M, N = walk.pred, walk.M, walk.pred.N
        alpha, beta = walk.criterion.weights
        zf = z_form(p, alpha, beta)
        x = walk.x0.copy()
        jerks = np.empty((M, 2))
        z: np.ndarray | None = None
        for k in range(M):
            H, f, G, hi, Aeq, beq = coupled_qp(walk, k, x)
            eq = Aeq.shape[0] > 0
            with warnings.catch_warnings():  # a failed solve is reported as None, then a typed error
                warnings.simplefilter("ignore")
                z = qpsolvers.solve_qp(H, f, G, hi, Aeq if eq else None, beq if eq else None, solver=solver,
                                       initvals=z if warm else None, **options)
            if z is None:
                raise _failed(walk, k, x, name)
            for a in range(2):
                jerks[k, a] = zf.D[0, 0] * (z[a * N] - p.Pzs[0] @ x[:, a])
            x = p.A @ x + np.outer(p.B, jerks[k])
        return jerks, SolveStats(name, "receding", qps=M, iterations=None)
    return run


def _failed(walk: Walk, k: int, x: np.ndarray, name: str) -> HwpgError:
    """Why a generic solver found no answer to QP k: infeasible (exit 3), or the solver's failure."""
    if first_infeasible_sample(walk, k, x) is not None or not _feasible(walk, k, x, walk.pred.N, True):
        return receding_infeasible(walk, k, x)
    return HwpgError(f"PBW: the solver {name} failed on the QP at t = {(k + walk.offset) * walk.pred.Tqp:.3f} s "
                     f"(a feasible QP): choose another with :setpbwparameters SOLVER")


def eq18_receding(walk: Walk) -> tuple[np.ndarray, SolveStats]:
    """Eq. 18 (no constraint) in receding horizon: a linear law u = −K x + G·Z_ref, evaluated at once."""
    p, M, N = walk.pred, walk.M, walk.pred.N
    alpha, beta = walk.criterion.weights
    law = eq18_law(p, alpha, beta)
    ref = walk.node_ref(0, M + N)
    w = np.lib.stride_tricks.sliding_window_view(ref, N, axis=0)[:M] @ law.G  # (M, 2)
    x = walk.x0.copy()
    jerks = np.empty((M, 2))
    Acl = p.A
    for k in range(M):
        jerks[k] = w[k] - law.K @ x
        x = Acl @ x + np.outer(p.B, jerks[k])
    return jerks, SolveStats("analytic", "receding", qps=M, active=np.zeros(M, dtype=np.int32))

