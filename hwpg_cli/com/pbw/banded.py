r"""The whole walk as one QP on a banded Hessian, solved by a dual active-set method.

A CoM whose jerk is held constant over each QP period :math:`T_{qp}` is a C² piecewise cubic
with knots at the QP samples, that is a **uniform cubic B-spline**: per axis,
:math:`c(t) = \sum_i c_i B_i(t)` with coefficients :math:`c_{-1} … c_{M+1}`. Every quantity the QP
needs at a time σ ∈ [0, 1] of QP period j is a combination of the four coefficients
:math:`c_{j-1} … c_{j+2}` (position, velocity, acceleration, jerk, ZMP :math:`c - \frac{z_c}{g}\ddot c`).
So, with the coefficients as the unknowns:

- there are no dynamics equality rows: the initial state fixes :math:`c_{-1}, c_0, c_1`; coming to
  rest at the end (ċ = c̈ = 0 at the last QP sample) is two equality rows per axis;
- the Hessian of eq. 20 (jerk² + α ċ² + β (p − p_ref)², at the QP samples) is banded with three
  sub-diagonals and the same for x and y: it is factored **once**, in O(M) (LAPACK ``dpbtrf``);
- a ZMP constraint row has at most eight non-zeros (four coefficients of each axis).

The QP is solved by Goldfarb and Idnani's dual active-set method: start from the optimum
without the ZMP constraints (the end-at-rest rows active), add the most violated row, drop rows
whose multiplier would become negative, until no row is violated. Each addition costs one banded
solve; the working-set matrix :math:`S = C_A P^{-1} C_A^T` is kept as a Cholesky factor. That is
fast when few rows bind: on listing 3 with the default weights 22 of its 7728 ZMP rows do.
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

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lapack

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


def _basis(s: float, Tq: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The four uniform cubic B-splines at σ = s of a period: values, first and second derivatives [1/s, 1/s²]."""
    b = np.array([(1 - s) ** 3, 3 * s**3 - 6 * s**2 + 4, -3 * s**3 + 3 * s**2 + 3 * s + 1, s**3]) / 6
    d1 = np.array([-(1 - s) ** 2, 3 * s**2 - 4 * s, -3 * s**2 + 2 * s + 1, s**2]) / (2 * Tq)
    d2 = np.array([1 - s, 3 * s - 2, 1 - 3 * s, s]) / Tq**2
    return b, d1, d2


@dataclass(frozen=True, eq=False)
class BandedQP:
    r"""min ½ wᵀ P w + qᵀ w  s.t. rows 0 … ne−1: g_i·w = b_i, the others g_i·w ≤ b_i.

    Unknowns ``w``: the free B-spline coefficients of x (M of them, :math:`c_2 … c_{M+1}`), then of y;
    P is block diagonal, the same band P_a for both axes. Every row is a direction ``n`` times one
    combination of four consecutive coefficients of each axis: a ZMP row reads ``n · p(k) ≤ b`` at
    control sample k (n a polygon edge's normal, or an axis; p(k) the ZMP's part that depends on w,
    the known coefficients' part is in b), a rest row ``ċ = 0`` or ``c̈ = 0`` of one axis at the end.
    Rows are never stored as a matrix: :meth:`values` evaluates them all through the ZMP of every
    sample, :meth:`row` gives one.

    Attributes:
        M: QP periods; r: control samples per QP period; Tq: QP period [s].
        band: (4, M) P_a in LAPACK lower band storage.
        q: (2M,) linear term. cfix: (3, 2) the coefficients :math:`c_{-1}, c_0, c_1` of x and y.
        W: (r, 4) the ZMP at the r control samples of a period from its four coefficients.
        ne: rest rows (first, the equalities); rest_idx, rest_w: (ne, 4) their coefficients and weights.
        nbox: samples whose polygon is a box: their rows come next, four per sample (+x, −x, +y, −y).
        sample, normal, b: per row (rest rows first, sample −1): control sample k, direction (m, 2)
            and bound (m,).
    """

    M: int
    r: int
    Tq: float
    band: np.ndarray
    q: np.ndarray
    cfix: np.ndarray
    W: np.ndarray
    ne: int
    rest_idx: np.ndarray
    rest_w: np.ndarray
    nbox: int
    sample: np.ndarray
    normal: np.ndarray
    b: np.ndarray
    #: (box samples, polygon samples, polygon normals x, y), contiguous (set by __post_init__)
    _rows: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # contiguous copies for values(), which runs once per row the active set adds
        g = self.ne + 4 * self.nbox
        object.__setattr__(self, "_rows", (np.ascontiguousarray(self.sample[self.ne:g:4]),
                                           np.ascontiguousarray(self.sample[g:]),
                                           np.ascontiguousarray(self.normal[g:, 0]),
                                           np.ascontiguousarray(self.normal[g:, 1])))

    def zmp(self, w: np.ndarray) -> np.ndarray:
        """(2, M·r): the part of the ZMP of x and y at every control sample that depends on w [m]."""
        M, r = self.M, self.r
        out = np.empty((2, M, r))
        pad = np.zeros(M + 3)
        for ax in range(2):
            pad[3:] = w[ax * M:(ax + 1) * M]
            for s in range(r):
                out[ax, :, s] = np.convolve(pad, self.W[s, ::-1], "valid")
        return out.reshape(2, M * r)

    def values(self, w: np.ndarray) -> np.ndarray:
        """g_i·w − b_i for every row (≤ 0: satisfied)."""
        out = np.empty(self.b.size)
        ne = self.ne
        for i in range(ne):
            ax = int(self.normal[i, 1])  # a rest row's direction is an axis
            out[i] = self.rest_w[i] @ w[ax * self.M + self.rest_idx[i]]
        zx, zy = self.zmp(w)
        kb, ks, nx, ny = self._rows
        g = ne + 4 * self.nbox
        box = out[ne:g].reshape(self.nbox, 4)
        box[:, 0] = zx[kb]
        np.negative(box[:, 0], out=box[:, 1])
        box[:, 2] = zy[kb]
        np.negative(box[:, 2], out=box[:, 3])
        v = out[g:]
        np.multiply(nx, zx[ks], out=v)
        v += ny * zy[ks]
        out -= self.b
        return out

    def row(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Row i as (4,) coefficient indices of one axis and their (4,) weights: the row is the direction
        ``normal[i]`` times that combination. Known coefficients have index 0 and weight 0, and come first."""
        if i < self.ne:
            return self.rest_idx[i], self.rest_w[i]
        k = int(self.sample[i])
        j = k // self.r
        idx = np.arange(j - 3, j + 1)  # the period's coefficients c_{j-1} … c_{j+2}, as free indices
        wz = np.where(idx >= 0, self.W[k % self.r], 0.0)
        return np.maximum(idx, 0), wz

    def jerks(self, w: np.ndarray) -> np.ndarray:
        """(M, 2) jerk of each QP period [m/s³] from the unknowns."""
        jw = np.array([-1.0, 3.0, -3.0, 1.0]) / self.Tq**3
        out = np.empty((self.M, 2))
        for ax in range(2):
            c = np.concatenate((self.cfix[:, ax], w[ax * self.M:(ax + 1) * self.M]))
            out[:, ax] = np.lib.stride_tricks.sliding_window_view(c, 4) @ jw
        return out


def _edge_table(polygons) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every polygon's edges as rows ``n·p ≤ o`` (a box: its four sides): normals, offsets, first edge, count."""
    normals, offsets, first, count = [], [], [], []
    total = 0
    for poly in polygons.polygons:
        if poly.is_box:
            x0, x1, y0, y1 = poly.box
            n = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
            o = np.array([x1, -x0, y1, -y0])
        else:
            n, o = poly.normals, poly.offsets
        first.append(total)
        count.append(len(o))
        total += len(o)
        normals.append(n)
        offsets.append(o)
    return np.vstack(normals), np.concatenate(offsets), np.array(first), np.array(count)


def banded_qp(T: float, r: int, h: float, M: int, alpha: float, beta: float, x0: np.ndarray,
              zref: np.ndarray, polygons, constrained: np.ndarray) -> BandedQP:
    """The whole-walk QP of eq. 19/20 in B-spline coefficients.

    Args:
        T: control period [s]; r: control periods per QP period; h: z_c/g [s²]; M: QP periods (≥ 4).
        x0: (3, 2) initial state; zref: (M, 2) heuristic ZMP at the QP samples [m].
        polygons: :class:`~hwpg_cli.com.pbw.constraints.SupportPolygons` (sample 0 at T).
        constrained: (M·r,) whether the ZMP is constrained at each control sample.

    The walk ends at rest (ċ = c̈ = 0 at the last QP sample), as eqs. 19 and 20 do in hwpg.
    """
    Tq = T * r
    nf = M + 3  # coefficients per axis, c_{-1} … c_{M+1} at index 0 … M+2
    b1, v1, a1 = _basis(1.0, Tq)
    jw = np.array([-1.0, 3.0, -3.0, 1.0]) / Tq**3
    zw1 = b1 - h * a1
    Q4 = np.outer(jw, jw) + alpha * np.outer(v1, v1) + beta * np.outer(zw1, zw1)
    # Σ over the QP periods j of the 4×4 block Q4 at coefficients j … j+3, in band storage:
    # full[d, i] = P[i + d, i].
    full = np.zeros((4, nf))
    for p in range(4):
        for d in range(4 - p):
            full[d, p:p + M] += Q4[p + d, p]
    b0, v0, a0 = _basis(0.0, Tq)
    cfix = np.linalg.solve(np.array([b0[:3], v0[:3], a0[:3]]), x0)  # (3, 2)
    # The Hessian between the free coefficients 3 … 5 and the fixed ones 0 … 2 (zero further on).
    coupling = np.zeros((3, 3))
    for i in range(3):
        for f in range(3):
            if 3 + i - f <= 3:
                coupling[i, f] = full[3 + i - f, f]
    q = np.empty(2 * M)
    for ax in range(2):
        lin = np.zeros(nf)
        for p in range(4):
            lin[p:p + M] -= beta * zw1[p] * zref[:, ax]
        lin[3:6] += coupling @ cfix[:, ax]
        q[ax * M:(ax + 1) * M] = lin[3:]
    # ZMP rows: one per edge of the polygon of each constrained control sample; the samples whose
    # polygon is a box first (four rows each, +x −x +y −y: values() evaluates them as a block).
    W = np.empty((r, 4))
    for s in range(r):
        bs, _, as_ = _basis((s + 1) / r, Tq)
        W[s] = bs - h * as_
    en, eo, efirst, ecount = _edge_table(polygons)
    K = M * r
    ks = np.nonzero(constrained[:K])[0]
    pk = polygons.extended(K)[ks]
    isbox = np.array([poly.is_box for poly in polygons.polygons])[pk]
    ks = np.concatenate((ks[isbox], ks[~isbox]))
    pk = np.concatenate((pk[isbox], pk[~isbox]))
    nbox = int(isbox.sum())
    per = ecount[pk]
    smp = np.repeat(ks, per)
    edge = np.arange(smp.size) - np.repeat(np.cumsum(per) - per, per) + np.repeat(efirst[pk], per)
    ne = 4  # the rest rows
    m = ne + smp.size
    sample = np.full(m, -1, dtype=np.int64)
    sample[ne:] = smp
    normal = np.zeros((m, 2))
    normal[:ne] = [[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0]]
    normal[ne:] = en[edge]
    b = np.zeros(m)
    b[ne:] = eo[edge]
    # The first three periods involve the known coefficients c_{-1}, c_0, c_1: their part of the ZMP
    # goes into the bound.
    early = np.nonzero((smp // r) < 3)[0] + ne
    if early.size:
        known = np.zeros((3 * r, 2))
        pad = np.zeros(6)
        for ax in range(2):
            pad[:3] = cfix[:, ax]
            known[:, ax] = (np.lib.stride_tricks.sliding_window_view(pad, 4) @ W.T).ravel()
        kk = sample[early]
        b[early] -= normal[early, 0] * known[kk, 0] + normal[early, 1] * known[kk, 1]
    # Rest rows: ċ = c̈ = 0 at σ = 1 of period M−1 (free coefficients M−4 … M−1), x then y.
    rest_idx = np.tile(np.arange(M - 4, M), (ne, 1))
    rest_w = np.array([v1, a1, v1, a1])
    return BandedQP(M, r, Tq, np.ascontiguousarray(full[:, 3:]), q, cfix, W, ne, rest_idx, rest_w, nbox, sample,
                    normal, b)


@dataclass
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


def solve(qp: BandedQP) -> ActiveSetResult | None:
    """The optimum by the dual active-set method, or None where it does not apply (see the module).

    The caller checks :func:`applies` first (before building ``qp``)."""
    c, info = lapack.dpbtrf(qp.band, lower=1)
    if info != 0:
        return None
    M, n, m = qp.M, 2 * qp.M, qp.b.size
    b = qp.b

    def inv_row(p: int, idx: np.ndarray, wz: np.ndarray) -> np.ndarray:
        """P⁻¹ g_p: one banded solve (both halves of g_p are the same vector, scaled by the direction)."""
        e = np.zeros(M)
        e[idx] = wz  # known coefficients come first (index 0, weight 0): the last write is the real one
        u, _ = lapack.dpbtrs(c, e, lower=1)
        return np.concatenate((qp.normal[p, 0] * u, qp.normal[p, 1] * u))

    X, _ = lapack.dpbtrs(c, -qp.q.reshape(2, M).T, lower=1)
    w = X.T.ravel()
    ws = _WorkingSet(MAX_ACTIVE + qp.ne, n)
    inset = np.zeros(m, bool)
    iterations = 0

    def add(p: int, eq: bool) -> bool:
        """Bring row p into the working set, dropping rows on the way; False: infeasible or too many."""
        nonlocal w, iterations
        idx, wz = qp.row(p)
        yp = inv_row(p, idx, wz)
        gc = np.concatenate((idx, idx + M))
        g = np.concatenate((qp.normal[p, 0] * wz, qp.normal[p, 1] * wz))
        gy = float(g @ yp[gc])
        lam_p = 0.0
        while True:
            iterations += 1
            if iterations > MAX_ITERATIONS:
                return False  # cycling on a degenerate working set: let piqp have it
            k = ws.k
            Ytg = ws.Yt[:k, gc] @ g if k else np.zeros(0)
            rr = ws.solve(Ytg)
            dirw = yp - rr @ ws.Yt[:k] if k else yp
            curv = float(g @ dirw[gc])  # how fast row p's value falls per unit of its multiplier
            t1 = (float(g @ w[gc]) - b[p]) / curv if curv > 1e-12 * gy else np.inf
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
            if not (np.isfinite(t1) or np.isfinite(t2)):
                return False  # row p cannot hold together with the working set: infeasible
            t = min(t1, t2)
            w = w - t * dirw
            ws.lam[:k] -= t * rr
            lam_p += t
            if t2 < t1:  # partial step: row `drop` leaves, then row p is tried again
                inset[ws.remove(drop)] = False
                continue
            if not ws.append(p, yp, Ytg, gy, lam_p, eq):
                return False
            inset[p] = True
            return True

    try:
        for p in range(qp.ne):
            if not add(p, True):
                return None
        for _ in range(3):  # GI's loop, then a projection that makes the working set exact, then again
            while True:
                viol = qp.values(w)
                viol[inset] = -np.inf
                p = int(np.argmax(viol))
                if viol[p] <= FEAS_TOL:
                    break
                if not add(p, False):
                    return None
            # The rounding of the updates (P's curvatures span 1e10 and more) leaves the working set's
            # rows satisfied to ~1e-8 only: project w back onto them (the correction is tiny, so is its error).
            for _ in range(2):
                res = qp.values(w)[ws.rows]
                w = w - ws.solve(res) @ ws.Yt[:ws.k]
            viol = qp.values(w)
            viol[inset] = -np.inf
            if viol.max() <= FEAS_TOL:
                break
        else:
            return None
    except np.linalg.LinAlgError:  # the working set lost its positive definiteness
        return None
    k = ws.k
    lam_rows = np.zeros(m)
    lam_rows[ws.rows] = ws.lam[:k]
    res = qp.values(w)
    if (res[qp.ne:].max() > CHECK_TOL or (qp.ne and np.abs(res[:qp.ne]).max() > CHECK_TOL)
            or (lam_rows[qp.ne:] < 0).any()):
        return None
    return ActiveSetResult(w, lam_rows, iterations, k - qp.ne)
