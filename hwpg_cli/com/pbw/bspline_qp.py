r"""The whole walk as one QP on a banded Hessian: the B-spline form of the CoM.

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

:mod:`~hwpg_cli.com.pbw.active_set` solves it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hwpg_cli.com.pbw.constraints import SupportPolygons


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
        # a rest row's direction is an axis: x rows read w[:M], y rows w[M:]
        rest = self.rest_idx + self.M * self.normal[:ne, 1:2].astype(np.int64)
        out[:ne] = np.einsum("ij,ij->i", self.rest_w, w[rest])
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

    def rows_of(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`row` of several rows at once: (k, 4) coefficient indices and (k, 4) weights."""
        idx = np.empty((ids.size, 4), dtype=np.int64)
        wz = np.empty((ids.size, 4))
        rest = ids < self.ne
        idx[rest], wz[rest] = self.rest_idx[ids[rest]], self.rest_w[ids[rest]]
        k = self.sample[ids[~rest]]
        full = (k // self.r)[:, None] + np.arange(-3, 1)[None, :]
        idx[~rest] = np.maximum(full, 0)
        wz[~rest] = np.where(full >= 0, self.W[k % self.r], 0.0)
        return idx, wz

    def jerks(self, w: np.ndarray) -> np.ndarray:
        """(M, 2) jerk of each QP period [m/s³] from the unknowns."""
        jw = np.array([-1.0, 3.0, -3.0, 1.0]) / self.Tq**3
        out = np.empty((self.M, 2))
        for ax in range(2):
            c = np.concatenate((self.cfix[:, ax], w[ax * self.M:(ax + 1) * self.M]))
            out[:, ax] = np.lib.stride_tricks.sliding_window_view(c, 4) @ jw
        return out


def _edge_table(polygons: SupportPolygons) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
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


def _hessian(Tq: float, h: float, M: int, alpha: float, beta: float) -> tuple[np.ndarray, np.ndarray]:
    """(4, M + 3) the Hessian over every coefficient in LAPACK lower band storage (full[d, i] = P[i + d, i]),
    and (4,) the ZMP's weights on a period's four coefficients at its QP sample."""
    b1, v1, a1 = _basis(1.0, Tq)
    jw = np.array([-1.0, 3.0, -3.0, 1.0]) / Tq**3
    zw1 = b1 - h * a1
    Q4 = np.outer(jw, jw) + alpha * np.outer(v1, v1) + beta * np.outer(zw1, zw1)
    # Σ over the QP periods j of the 4×4 block Q4 at coefficients j … j+3
    full = np.zeros((4, M + 3))
    for p in range(4):
        for d in range(4 - p):
            full[d, p:p + M] += Q4[p + d, p]
    return full, zw1


def _linear(full: np.ndarray, zw1: np.ndarray, beta: float, cfix: np.ndarray, zref: np.ndarray) -> np.ndarray:
    """(2M,) the linear term of the free coefficients: the reference's pull and the known coefficients' part."""
    M = zref.shape[0]
    # The Hessian between the free coefficients 3 … 5 and the fixed ones 0 … 2 (zero further on).
    coupling = np.zeros((3, 3))
    for i in range(3):
        for f in range(3):
            if 3 + i - f <= 3:
                coupling[i, f] = full[3 + i - f, f]
    q = np.empty(2 * M)
    for ax in range(2):
        lin = np.zeros(M + 3)
        for p in range(4):
            lin[p:p + M] -= beta * zw1[p] * zref[:, ax]
        lin[3:6] += coupling @ cfix[:, ax]
        q[ax * M:(ax + 1) * M] = lin[3:]
    return q


def _zmp_rows(polygons: SupportPolygons, constrained: np.ndarray, M: int, r: int,
              ne: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Sample, normal and bound of every row after the ne rest rows, and how many samples are boxes.

    One row per edge of the polygon of each constrained control sample; the samples whose polygon is a box
    first (four rows each, +x −x +y −y: values() evaluates them as a block)."""
    en, eo, efirst, ecount = _edge_table(polygons)
    K = M * r
    ks = np.nonzero(constrained[:K])[0]
    pk = polygons.extended(K)[ks]
    isbox = np.array([poly.is_box for poly in polygons.polygons])[pk]
    ks = np.concatenate((ks[isbox], ks[~isbox]))
    pk = np.concatenate((pk[isbox], pk[~isbox]))
    per = ecount[pk]
    smp = np.repeat(ks, per)
    edge = np.arange(smp.size) - np.repeat(np.cumsum(per) - per, per) + np.repeat(efirst[pk], per)
    m = ne + smp.size
    sample = np.full(m, -1, dtype=np.int64)
    sample[ne:] = smp
    normal = np.zeros((m, 2))
    normal[ne:] = en[edge]
    b = np.zeros(m)
    b[ne:] = eo[edge]
    return sample, normal, b, int(isbox.sum())


def _move_known(b: np.ndarray, sample: np.ndarray, normal: np.ndarray, cfix: np.ndarray, W: np.ndarray,
                r: int, ne: int) -> None:
    """The first three periods involve the known coefficients c_{-1}, c_0, c_1: their part of the ZMP goes
    into the bound ``b`` (of the rows being built, in place)."""
    early = np.nonzero((sample[ne:] // r) < 3)[0] + ne
    if not early.size:
        return
    known = np.zeros((3 * r, 2))
    pad = np.zeros(6)
    for ax in range(2):
        pad[:3] = cfix[:, ax]
        known[:, ax] = (np.lib.stride_tricks.sliding_window_view(pad, 4) @ W.T).ravel()
    kk = sample[early]
    b[early] -= normal[early, 0] * known[kk, 0] + normal[early, 1] * known[kk, 1]


def banded_qp(T: float, r: int, h: float, M: int, alpha: float, beta: float, x0: np.ndarray,
              zref: np.ndarray, polygons: SupportPolygons, constrained: np.ndarray) -> BandedQP:
    """The whole-walk QP of eq. 19/20 in B-spline coefficients.

    Args:
        T: control period [s]; r: control periods per QP period; h: z_c/g [s²]; M: QP periods (≥ 4).
        x0: (3, 2) initial state; zref: (M, 2) heuristic ZMP at the QP samples [m].
        polygons: :class:`~hwpg_cli.com.pbw.constraints.SupportPolygons` (sample 0 at T).
        constrained: (M·r,) whether the ZMP is constrained at each control sample.

    The walk ends at rest (ċ = c̈ = 0 at the last QP sample), as eqs. 19 and 20 do in hwpg.
    """
    Tq = T * r
    full, zw1 = _hessian(Tq, h, M, alpha, beta)
    b0, v0, a0 = _basis(0.0, Tq)
    cfix = np.linalg.solve(np.array([b0[:3], v0[:3], a0[:3]]), x0)  # (3, 2)
    q = _linear(full, zw1, beta, cfix, zref)
    W = np.empty((r, 4))  # the ZMP at the r control samples of a period from its four coefficients
    for s in range(r):
        bs, _, as_ = _basis((s + 1) / r, Tq)
        W[s] = bs - h * as_
    ne = 4  # the rest rows
    sample, normal, b, nbox = _zmp_rows(polygons, constrained, M, r, ne)
    normal[:ne] = [[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0]]
    _move_known(b, sample, normal, cfix, W, r, ne)
    # Rest rows: ċ = c̈ = 0 at σ = 1 of period M−1 (free coefficients M−4 … M−1), x then y.
    _, v1, a1 = _basis(1.0, Tq)
    rest_idx = np.tile(np.arange(M - 4, M), (ne, 1))
    rest_w = np.array([v1, a1, v1, a1])
    return BandedQP(M, r, Tq, np.ascontiguousarray(full[:, 3:]), q, cfix, W, ne, rest_idx, rest_w, nbox, sample,
                    normal, b)
