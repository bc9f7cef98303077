"""The whole walk as one QP: the generic sparse back-ends (through qpsolvers) and the banded default.

The generic back-ends solve the sparse multiple-shooting form (states and jerks as variables, a
banded KKT system, :func:`~hwpg_cli.com.pbw.formulation.whole_walk_qp`), each through
``qpsolvers.solve_qp(..., solver=name)``; the default, ``banded``, is hwpg's dual active set on the
B-spline form (:mod:`~hwpg_cli.com.pbw.bspline_qp`, :mod:`~hwpg_cli.com.pbw.active_set`), which hands
the walks it does not fit to piqp.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from hwpg_cli.com.pbw import active_set, bspline_qp
from hwpg_cli.com.pbw.formulation import SparseQP, prediction, whole_walk_qp
from hwpg_cli.com.pbw.walk import SolveStats, Walk, rejected
from hwpg_cli.errors import PlanRejected

Solve = Callable[[SparseQP], np.ndarray | None]


def qpsolvers_solve(solver: str, **options: Any) -> Solve:
    """The sparse QP h_l ≤ G z ≤ h_u, A z = b given to ``qpsolvers.solve_qp`` as G z ≤ h (the finite sides)."""
    def solve(qp: SparseQP) -> np.ndarray | None:
        import qpsolvers
        import scipy.sparse as sp

        fin_u, fin_l = np.isfinite(qp.hu), np.isfinite(qp.hl)
        G = sp.vstack((qp.G[fin_u], -qp.G[fin_l]), format="csc")
        h = np.concatenate((qp.hu[fin_u], -qp.hl[fin_l]))
        with warnings.catch_warnings():  # a failed solve is reported as None (then a located PlanRejected),
            warnings.simplefilter("ignore")  # not as a warning line before the one-line error
            return qpsolvers.solve_qp(qp.P, qp.c, G, h, qp.A, qp.b, solver=solver, **options)
    return solve


def _piqp_options() -> dict[str, Any]:
    """piqp's tolerances, and its KKT solver with the dynamics rows condensed into the Hessian block: the same
    answer (3e-13) with a smaller factorisation, 24 % faster on listing 3 (docs/pbw.md)."""
    import piqp

    options: dict[str, Any] = {"eps_abs": 1e-9, "eps_rel": 1e-10}
    cond = getattr(getattr(piqp, "KKTSolver", None), "sparse_ldlt_eq_cond", None)
    if cond is not None:
        options["kkt_solver"] = cond
    return options


#: hwpg's solver name → (the qpsolvers solver, its options, built when the solver is used)
GENERIC: dict[str, tuple[str, Callable[[], dict[str, Any]]]] = {
    "piqp": ("piqp", _piqp_options),
    "clarabel": ("clarabel", lambda: {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}),
    "osqp": ("osqp", lambda: {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 200000, "polishing": True}),
    "proxsuite": ("proxqp", lambda: {"eps_abs": 1e-8, "max_iter": 20000, "backend": "sparse"}),
}


def _solve_of(name: str) -> Solve:
    solver, options = GENERIC[name]
    return qpsolvers_solve(solver, **options())


def _sparse_qp(walk: Walk, constrained: np.ndarray) -> SparseQP:
    pred1 = prediction(walk.T, walk.r, 1, walk.h)
    return whole_walk_qp(pred1, walk.criterion, walk.x0, walk.node_ref(0, walk.M), walk.polygons, walk.M,
                         constrained)


def generic_whole(name: str) -> Callable[[Walk], tuple[np.ndarray, SolveStats]]:
    """The whole walk by the generic back-end ``name`` (a key of :data:`GENERIC`)."""
    def run(walk: Walk) -> tuple[np.ndarray, SolveStats]:
        solve = _solve_of(name)
        qp = _sparse_qp(walk, walk.constrained(walk.M * walk.r))
        z = solve(qp)
        if z is None:
            raise _whole_infeasible(walk, solve)
        return qp.jerks(z), SolveStats(name, "whole", qps=1, iterations=None)
    return run


def _whole_infeasible(walk: Walk, solve: Solve) -> PlanRejected:
    """Bisection on the number of constrained control samples of the whole walk."""
    n = walk.M * walk.r
    base = walk.constrained(n)

    def feasible(upto: int) -> bool:
        return solve(_sparse_qp(walk, base & (np.arange(n) < upto))) is not None

    if feasible(n):
        return rejected(walk, None, n - 1, "the CoM cannot come to rest by the end of the walk")
    lo, hi = 0, n
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if feasible(mid):
            lo = mid
        else:
            hi = mid
    return rejected(walk, None, hi - 1)


def banded_whole(walk: Walk) -> tuple[np.ndarray, SolveStats]:
    """The B-spline form on a banded Hessian, dual active set; where that does not apply (small β, many binding
    rows, infeasible) piqp solves the walk, and the stats say so (``fallback_from``)."""
    alpha, beta = walk.criterion.weights
    if walk.criterion.constrained and active_set.applies(beta, walk.M):
        qp = bspline_qp.banded_qp(walk.T, walk.r, walk.h, walk.M, alpha, beta, walk.x0, walk.node_ref(0, walk.M),
                                  walk.polygons, walk.constrained(walk.M * walk.r))
        res = active_set.solve(qp)
        if res is not None:
            return qp.jerks(res.w), SolveStats("banded", "whole", qps=1, iterations=res.iterations,
                                               active=np.array([res.active], dtype=np.int32))
    jerks, stats = generic_whole("piqp")(walk)
    return jerks, dataclasses.replace(stats, fallback_from="banded")
