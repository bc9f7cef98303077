r"""Goldfarb and Idnani's dual active set on the banded B-spline QP (:mod:`~hwpg_cli.com.pbw.bspline_qp`).

The QP is solved by Goldfarb and Idnani's dual active-set method: start from the optimum
without the ZMP constraints (the end-at-rest rows active), add the most violated row, drop rows
whose multiplier would become negative, until no row is violated. Each addition costs one banded
solve; the working-set matrix :math:`S = C_A P^{-1} C_A^T` is kept as a Cholesky factor. That is
fast when few rows bind: on listing 3 with the default weights 22 of its 7728 ZMP rows do.

**Warm start.** Adding the binding rows one at a time costs one pass over every row and one banded
solve each. Most of them can be guessed from the optimum without ZMP rows: where its ZMP leaves a
polygon over a run of consecutive samples, the most violated row of that run. The guessed rows are
held as equalities all at once (one banded solve with as many right-hand sides, one Cholesky
factor), less those whose multiplier comes out negative, again until none does; that working set is
dual feasible, so GI goes on from it and only adds what is still violated (on listing 3: 18 rows
guessed, 4 added, instead of 26 additions; the same optimum to rounding).

The updates are exact to about 1e-6 relative only (the curvatures below): once no row is violated,
w is projected back onto the working set's rows, which makes them, and the rest at the end, hold
to rounding; the optimum itself is good to a few µm of CoM.

Its limits, where :func:`solve` returns None and the caller uses piqp instead: the Hessian's
curvature spans :math:`64/T_{qp}^6` (the jerk, at the highest frequency) down to β (the
reference, at the lowest), so below :data:`BETA_MIN` (eq. 19, small β) the factorisation is not
trusted; more than :data:`MAX_ACTIVE` binding rows (the dense working-set factor grows) or
:data:`MAX_ITERATIONS` additions and drops (cycling); a walk shorter than four QP periods; a
working set that loses its positive definiteness to rounding; and an infeasible QP (piqp's
bisection then names the time).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack

from hwpg_cli.com.pbw.bspline_qp import BandedQP

#: below this β (weight of the reference, relative to the jerk) the banded factorisation is not used
BETA_MIN = 100.0
#: the working set may not grow beyond this many rows (then piqp solves the walk)
MAX_ACTIVE = 150
#: additions and drops together, a guard against cycling
MAX_ITERATIONS = 4 * MAX_ACTIVE
#: a ZMP row counts as violated beyond this [m]
FEAS_TOL = 1e-11
#: the answer must satisfy every ZMP row to this [m], and the rest at the end to this [m/s, m/s²]
CHECK_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class ActiveSetResult:
    """w: the optimum; lam: (m,) multipliers; iterations: rows added or dropped; active: binding ZMP rows."""

    w: np.ndarray
    lam: np.ndarray
    iterations: int
    active: int


class _WorkingSet:
    """The rows held as equalities: Y = P⁻¹ C_Aᵀ (as rows), S = C_A P⁻¹ C_Aᵀ and its Cholesky factor L."""

    def __init__(self, cap: int, n: int):
        size = min(cap, 64)  # grown on demand: a few rows bind on most walks
        self.Yt = np.empty((size, n))
        self.S = np.zeros((size, size))
        self.L = np.zeros((size, size), order="F")
        self.lam = np.zeros(size)
        self.eq = np.zeros(size, bool)
        self.rows: list[int] = []
        self.cap = cap

    def _grow(self) -> None:
        k, size = self.k, 2 * self.Yt.shape[0]
        self.Yt = np.vstack((self.Yt, np.empty_like(self.Yt)))
        for name in ("S", "L"):
            old = getattr(self, name)
            new = np.zeros((size, size), order="F" if name == "L" else "C")
            new[:k, :k] = old[:k, :k]
            setattr(self, name, new)
        self.lam = np.concatenate((self.lam, np.zeros(size - k)))[:size]
        self.eq = np.concatenate((self.eq, np.zeros(size - k, bool)))[:size]

    @property
    def k(self) -> int:
        return len(self.rows)

    def append(self, row: int, y: np.ndarray, Ytg: np.ndarray, gy: float, lam: float, eq: bool) -> bool:
        k = self.k
        if k >= self.cap:
            return False
        if k:
            l21, _ = lapack.dtrtrs(self.L[:k, :k], Ytg, lower=1)
            d = gy - float(l21 @ l21)
        else:
            l21, d = Ytg, gy
        if d <= 1e-12 * gy:
            return False  # the row depends on the working set
        if k == self.Yt.shape[0]:
            self._grow()
        self.L[k, :k], self.L[k, k] = l21, np.sqrt(d)
        self.Yt[k] = y
        self.S[k, :k] = self.S[:k, k] = Ytg
        self.S[k, k] = gy
        self.lam[k], self.eq[k] = lam, eq
        self.rows.append(row)
        return True

    def remove(self, i: int) -> int:
        k = self.k
        keep = np.r_[0:i, i + 1:k]
        row = self.rows.pop(i)
        self.Yt[:k - 1] = self.Yt[keep]
        self.S[:k - 1, :k - 1] = self.S[np.ix_(keep, keep)]
        self.lam[:k - 1] = self.lam[keep]
        self.eq[:k - 1] = self.eq[keep]
        self.L[:, :] = 0.0
        if k > 1:
            Lk, info = lapack.dpotrf(self.S[:k - 1, :k - 1], lower=1, clean=1)
            if info != 0:
                raise np.linalg.LinAlgError("the working set lost its positive definiteness")
            self.L[:k - 1, :k - 1] = Lk
        return row

    def start(self, rows: np.ndarray, Yt: np.ndarray, S: np.ndarray, L: np.ndarray, lam: np.ndarray,
              eq: np.ndarray) -> None:
        """Hold ``rows`` (with their Y, S, its factor L and their multipliers), in place of an empty set."""
        k = rows.size
        while self.Yt.shape[0] < k:
            self._grow()
        self.Yt[:k], self.S[:k, :k], self.L[:k, :k] = Yt, S, L
        self.lam[:k], self.eq[:k] = lam, eq
        self.rows = [int(i) for i in rows]

    def solve(self, v: np.ndarray) -> np.ndarray:
        """S⁻¹ v."""
        k = self.k
        if not k:
            return np.zeros(0)
        x, _ = lapack.dpotrs(self.L[:k, :k], v, lower=1)
        return x


def applies(beta: float, M: int) -> bool:
    """Whether the form is worth trying: β large enough for the banded factorisation, four QP periods at least."""
    return beta >= BETA_MIN and M >= 4

class _Row:
    """Row p of the QP as the active set uses it: g (8,) on the coefficients gc (8,), y = P⁻¹ g_p, gᵀ P⁻¹ g."""

    def __init__(self, qp: BandedQP, chol: np.ndarray, p: int):
        M = qp.M
        idx, wz = qp.row(p)
        e = np.zeros(M)
        e[idx] = wz  # known coefficients come first (index 0, weight 0): the last write is the real one
        u, _ = lapack.dpbtrs(chol, e, lower=1)  # one banded solve: both halves of g_p are u, scaled
        self.p = p
        self.y = np.concatenate((qp.normal[p, 0] * u, qp.normal[p, 1] * u))
        self.gc = np.concatenate((idx, idx + M))
        self.g = np.concatenate((qp.normal[p, 0] * wz, qp.normal[p, 1] * wz))
        self.gy = float(self.g @ self.y[self.gc])


class _DualActiveSet:
    """One run of the method on ``qp`` (the banded Hessian's Cholesky factor ``chol`` given)."""

    def __init__(self, qp: BandedQP, chol: np.ndarray):
        self.qp, self.chol = qp, chol
        X, _ = lapack.dpbtrs(chol, -qp.q.reshape(2, qp.M).T, lower=1)
        self.w = X.T.ravel()  # the optimum without any row
        self.ws = _WorkingSet(MAX_ACTIVE + qp.ne, 2 * qp.M)
        self.inset = np.zeros(qp.b.size, bool)
        self.iterations = 0

    def add(self, p: int, eq: bool) -> bool:
        """Bring row p into the working set, dropping rows on the way; False: infeasible or too many."""
        row, ws = _Row(self.qp, self.chol, p), self.ws
        lam_p = 0.0
        while True:
            self.iterations += 1
            if self.iterations > MAX_ITERATIONS:
                return False  # cycling on a degenerate working set: let piqp have it
            k = ws.k
            Ytg = ws.Yt[:k, row.gc] @ row.g if k else np.zeros(0)
            rr = ws.solve(Ytg)
            dirw = row.y - rr @ ws.Yt[:k] if k else row.y
            t1, t2, drop = self._steps(row, dirw, rr, eq)
            if not (np.isfinite(t1) or np.isfinite(t2)):
                return False  # row p cannot hold together with the working set: infeasible
            t = min(t1, t2)
            self.w = self.w - t * dirw
            ws.lam[:k] -= t * rr
            lam_p += t
            if t2 < t1:  # partial step: row `drop` leaves, then row p is tried again
                self.inset[ws.remove(drop)] = False
                continue
            if not ws.append(p, row.y, Ytg, row.gy, lam_p, eq):
                return False
            self.inset[p] = True
            return True

    def _steps(self, row: _Row, dirw: np.ndarray, rr: np.ndarray, eq: bool) -> tuple[float, float, int]:
        """(full step t1 that satisfies row p, partial step t2 at which working row ``drop`` reaches 0, drop)."""
        ws, k = self.ws, self.ws.k
        curv = float(row.g @ dirw[row.gc])  # how fast row p's value falls per unit of its multiplier
        value = float(row.g @ self.w[row.gc]) - self.qp.b[row.p]
        t1 = value / curv if curv > 1e-12 * row.gy else np.inf
        # The working set's multipliers move by −t·rr: the first inequality to reach 0 blocks (an
        # equality row p moves either way, t1 < 0 too, and never drops anything).
        t2, drop = np.inf, -1
        if k and not eq:
            cand = ~ws.eq[:k] & (rr > 0)
            if cand.any():
                ratios = np.full(k, np.inf)
                ratios[cand] = ws.lam[:k][cand] / rr[cand]
                drop = int(np.argmin(ratios))
                t2 = float(ratios[drop])
        return t1, t2, drop

    def violated(self) -> np.ndarray:
        """g_i·w − b_i of every row, −inf for the working set's."""
        viol = self.qp.values(self.w)
        viol[self.inset] = -np.inf
        return viol

    def guess(self, v: np.ndarray) -> np.ndarray:
        """Rows to start from: the rest rows and, of each run of consecutive control samples over which one edge
        is violated by the optimum without ZMP rows (v: its values), its most violated row."""
        qp = self.qp
        viol = np.nonzero(v[qp.ne:] > FEAS_TOL)[0] + qp.ne
        if not viol.size:
            return np.arange(qp.ne)
        nx, ny, smp = qp.normal[viol, 0], qp.normal[viol, 1], qp.sample[viol]
        order = np.lexsort((smp, ny, nx))
        viol, nx, ny, smp = viol[order], nx[order], ny[order], smp[order]
        new = np.r_[True, (nx[1:] != nx[:-1]) | (ny[1:] != ny[:-1]) | (np.diff(smp) > 1)]
        run = np.cumsum(new) - 1
        best = viol[np.lexsort((-v[viol], run))][np.nonzero(new)[0]]  # the first of each run by decreasing value
        if best.size > MAX_ACTIVE // 2:
            best = best[np.argsort(-v[best])[:MAX_ACTIVE // 2]]
        return np.concatenate((np.arange(qp.ne), np.sort(best)))

    def warm_start(self, rows: np.ndarray, b0: np.ndarray) -> bool:
        """Start GI from ``rows`` held as equalities, less those whose multiplier comes out negative (again until
        none does): a dual-feasible start, so GI then only adds what is still violated. False: the rows are
        degenerate (their S is not positive definite); the caller then starts from the rest rows alone."""
        qp, w0 = self.qp, self.w  # b0: values(w0)
        while True:
            eq = rows < qp.ne
            idx, wz = qp.rows_of(rows)
            E = np.zeros((qp.M, rows.size))
            nz = wz != 0.0  # the known coefficients (index 0, weight 0) left out: each entry written once
            E[idx[nz], np.nonzero(nz)[0]] = wz[nz]
            U, _ = lapack.dpbtrs(self.chol, E, lower=1)
            N = qp.normal[rows]
            S = (N @ N.T) * (E.T @ U)
            L, info = lapack.dpotrf(S, lower=1, clean=1)
            if info != 0:
                return False
            lam, _ = lapack.dpotrs(L, b0[rows], lower=1)
            neg = ~eq & (lam < 0)
            if not neg.any():
                break
            rows = rows[~neg]
        Yt = np.hstack((N[:, :1] * U.T, N[:, 1:] * U.T))
        self.w = w0 - lam @ Yt
        self.ws.start(rows, Yt, S, L, lam, eq)
        self.inset[rows] = True
        return True

    def run(self, warm: bool = True) -> bool:
        """The rest rows and a guess (``warm``; else the rest rows alone), then GI's loop, a projection that makes
        the working set exact, and again; False: the method gave up (infeasible, too many rows, cycling)."""
        v0 = self.qp.values(self.w)
        if not (warm and self.warm_start(self.guess(v0), v0)):
            for p in range(self.qp.ne):
                if not self.add(p, True):
                    return False
        for _ in range(3):
            while True:
                viol = self.violated()
                p = int(np.argmax(viol))
                if viol[p] <= FEAS_TOL:
                    break
                if not self.add(p, False):
                    return False
            self.project()
            if self.violated().max() <= FEAS_TOL:
                return True
        return False

    def project(self) -> None:
        """The rounding of the updates (P's curvatures span 1e10 and more) leaves the working set's rows satisfied
        to ~1e-8 only: project w back onto them (the correction is tiny, so is its error)."""
        ws = self.ws
        for _ in range(2):
            res = self.qp.values(self.w)[ws.rows]
            self.w = self.w - ws.solve(res) @ ws.Yt[:ws.k]

    def result(self) -> ActiveSetResult | None:
        """The answer, checked: every row holds, the rest rows to CHECK_TOL, no negative multiplier (else None)."""
        qp, ws = self.qp, self.ws
        lam_rows = np.zeros(qp.b.size)
        lam_rows[ws.rows] = ws.lam[:ws.k]
        res = qp.values(self.w)
        if (res[qp.ne:].max() > CHECK_TOL or (qp.ne and np.abs(res[:qp.ne]).max() > CHECK_TOL)
                or (lam_rows[qp.ne:] < 0).any()):
            return None
        return ActiveSetResult(self.w, lam_rows, self.iterations, ws.k - qp.ne)


def solve(qp: BandedQP, warm: bool = True) -> ActiveSetResult | None:
    """The optimum by the dual active-set method, or None where it does not apply (see the module).

    ``warm``: start from the guessed working set (:meth:`_DualActiveSet.guess`), else from the rest rows alone
    (the textbook start; the same optimum, more additions). The caller checks :func:`applies` first (before
    building ``qp``)."""
    chol, info = lapack.dpbtrf(qp.band, lower=1)
    if info != 0:
        return None
    method = _DualActiveSet(qp, chol)
    try:
        if not method.run(warm):
            return None
    except np.linalg.LinAlgError:  # the working set lost its positive definiteness
        return None
    return method.result()
