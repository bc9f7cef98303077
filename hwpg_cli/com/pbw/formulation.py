r"""The QPs of section 6.3 (Wieber 2006), as matrices.

Cart-table model per horizontal axis, state :math:`x = [c, \dot c, \ddot c]`,
input the CoM jerk held constant over each QP period :math:`T_{qp}` (a whole
number ``r`` of control periods :math:`T`), ZMP :math:`p = c - \frac{z_c}{g}\ddot c`.
Over a horizon of ``N`` QP periods (eqs. 15, 16):

.. math:: Z = P_{zs} x_k + P_{zu} X, \qquad \dot C = P_{vs} x_k + P_{vu} X

with :math:`P_{zu}`, :math:`P_{vu}` lower-triangular Toeplitz (constant diagonals). The
ZMP at *every control sample* of the horizon is :math:`Z_f = P_{fs} x_k + P_{fu} X`
(its rows at the ends of the QP periods are those of :math:`P_{zu}`).

The three criteria (jerk weight 1, as the paper writes them):

- eq. 18 — :math:`\min \tfrac12\|X\|^2 + \tfrac{\beta}{2}\|Z - Z^{ref}\|^2`, no
  constraint: :math:`X = -(P_{zu}^T P_{zu} + \tfrac{1}{\beta} I)^{-1} P_{zu}^T (P_{zs} x_k - Z^{ref})`,
  which is eq. 18 with :math:`R/Q = 1/\beta`; hwpg uses Kajita's :math:`R/Q = 10^{-6}`.
- eq. 19 — :math:`\min \tfrac12\|X\|^2` subject to the ZMP inside the support polygons,
  and (hwpg) the walk ends at rest: :math:`\dot c = \ddot c = 0` at the last sample of the plan.
- eq. 20 — :math:`\min \tfrac12\|X\|^2 + \tfrac{\alpha}{2}\|\dot C\|^2 + \tfrac{\beta}{2}\|Z - Z^{ref}\|^2`
  subject to the same constraints.

**Change of variables.** :math:`P_{zu}` is invertible (its diagonal is
:math:`T^3/6 - z_c T/g \neq 0`), so the QP can be written in the ZMPs
:math:`Z` themselves: :math:`X = D (Z - P_{zs} x_k)`, :math:`D = P_{zu}^{-1}` (again lower-triangular
Toeplitz). The ZMP constraints at the QP samples become simple **bounds**
on the variables; the Hessian

.. math:: H = D^T D + \alpha D^T P_{vu}^T P_{vu} D + \beta I

does not depend on the time, and the linear term is :math:`F x_k - \beta Z^{ref}`.
Over a horizon of 1.5 s, cond(:math:`P_{zu}`) ≈ 570: harmless (over a whole walk of
900 QP samples it is 1e16, which is why the whole walk is solved in the sparse
multiple-shooting form of :func:`whole_walk_qp` instead).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from hwpg_cli.com.cart_table import discrete, zmp_row

if TYPE_CHECKING:  # scipy.sparse is imported only by the sparse whole-walk form (40 ms): not the default's path
    import scipy.sparse as sp


@dataclass(frozen=True, eq=False)
class Prediction:
    """Prediction matrices over a horizon of N QP periods of r control periods each.

    Attributes:
        T: control period [s]; r: control periods per QP period; N: horizon.
        h: z_c / g [s²].
        A, B: the model over one QP period.
        Pzs, Pzu: (N, 3), (N, N) ZMP at the QP samples (end of each QP period).
        Pvs, Pvu: CoM velocity at the QP samples; Pas, Pau: CoM acceleration there.
        Pfs, Pfu: (N·r, 3), (N·r, N) ZMP at every control sample; row i·r + s − 1 is
            the s-th control sample of QP period i (s = r is the QP sample).
        Pts, Ptu: (2, 3), (2, N) CoM velocity and acceleration at the end of the horizon.
        As, Bs: (r, 3, 3), (r, 3) the model over s = 1 … r control periods.
    """

    T: float
    r: int
    N: int
    h: float
    A: np.ndarray
    B: np.ndarray
    Pzs: np.ndarray
    Pzu: np.ndarray
    Pvs: np.ndarray
    Pvu: np.ndarray
    Pas: np.ndarray
    Pau: np.ndarray
    Pfs: np.ndarray
    Pfu: np.ndarray
    Pts: np.ndarray
    Ptu: np.ndarray
    As: np.ndarray
    Bs: np.ndarray

    @property
    def Tqp(self) -> float:
        return self.T * self.r


@functools.lru_cache(maxsize=8)
def prediction(T: float, r: int, N: int, h: float) -> Prediction:
    """Build the prediction matrices (cached: they depend on T, r, N and z_c/g only)."""
    Tq = T * r
    A, B, C = discrete(Tq, h)
    As = np.empty((r, 3, 3))
    Bs = np.empty((r, 3))
    for s in range(1, r + 1):
        As[s - 1], Bs[s - 1], _ = discrete(s * T, h)
    # Powers A^i (i = 0 … N) and impulse responses A^m B.
    Ap = np.empty((N + 1, 3, 3))
    Ap[0] = np.eye(3)
    for i in range(1, N + 1):
        Ap[i] = A @ Ap[i - 1]
    S = Ap[:N] @ B  # (N, 3): A^m B, m = 0 … N-1
    lower = np.subtract.outer(np.arange(N), np.arange(N))  # i - j
    mask = lower >= 0
    g_z = S @ C  # C A^m B
    g_v = S[:, 1]
    g_a = S[:, 2]
    Pzs = Ap[1:].transpose(0, 2, 1) @ C  # rows C A^i, i = 1 … N
    Pzu = np.where(mask, g_z[np.clip(lower, 0, N - 1)], 0.0)
    Pvs = Ap[1:, 1, :]
    Pvu = np.where(mask, g_v[np.clip(lower, 0, N - 1)], 0.0)
    Pas = Ap[1:, 2, :]
    Pau = np.where(mask, g_a[np.clip(lower, 0, N - 1)], 0.0)
    # Every control sample: p(i, s) = C A_s x_i + C B_s u_i with x_i = A^i x_k + Σ_{j<i} A^{i-1-j} B u_j.
    CAs = As.transpose(0, 2, 1) @ C  # (r, 3): C A_s
    CBs = Bs @ C  # (r,)
    Pfs = np.einsum("sa,iab->isb", CAs, Ap[:N]).reshape(N * r, 3)
    Pfu3 = np.zeros((N, r, N))
    resp = np.vstack((np.zeros(3), S[:N - 1])) @ CAs.T  # (N, r): row m is C A_s A^{m-1} B (m >= 1)
    d = np.clip(lower, 0, N - 1)
    for s in range(r):
        Pfu3[:, s, :] = np.where(lower >= 1, resp[d, s], 0.0)
        Pfu3[np.arange(N), s, np.arange(N)] = CBs[s]
    Pfu = Pfu3.reshape(N * r, N)
    Pts = Ap[N][1:3]
    Ptu = (Ap[:N][::-1] @ B)[:, 1:3].T  # A^{N-1-j} B
    return Prediction(T, r, N, h, A, B, Pzs, Pzu, Pvs, Pvu, Pas, Pau, Pfs, Pfu, Pts, Ptu, As, Bs)


@dataclass(frozen=True)
class Criterion:
    """Which QP and its weights.

    Attributes:
        formulation: ``"eq18"``, ``"eq19"`` or ``"eq20"``.
        alpha: weight of the CoM velocity (eq. 20), relative to the jerk.
        beta: weight of the distance of the ZMP to the heuristic reference, relative to the jerk.
        constrained: the ZMP constraints apply (eq. 19, 20); then the plan also ends at rest
            (ċ = c̈ = 0 at its last sample), which eq. 19 needs: minimum jerk alone lets the CoM drift on
            during the final standing.
    """

    formulation: str
    alpha: float
    beta: float

    @property
    def constrained(self) -> bool:
        return self.formulation != "eq18"

    @property
    def weights(self) -> tuple[float, float]:
        """(α, β) actually used: eq. 19 has neither."""
        return (0.0, 0.0) if self.formulation == "eq19" else (self.alpha, self.beta)


#: Kajita's weights (Q = 1 on the ZMP error, R = 1e-6 on the jerk) as eq. 18's β = Q/R
KAJITA_BETA = 1e6


@dataclass(frozen=True, eq=False)
class ZForm:
    """One axis of the horizon QP in the ZMP variables Z (the change of variables X = D (Z − Pzs x)).

    Attributes:
        H: (N, N) Hessian. F: (N, 3) so that the linear term is F x − β Z_ref.
        D: (N, N) = Pzu⁻¹; first jerk u_0 = D[0, 0]·(Z_0 − Pzs[0] x).
        Mf, Ef: ZMP at every control sample Z_f = Mf Z + Ef x (rows at QP samples: unit rows).
        Mv, Ev, Ma, Ea: CoM velocity and acceleration at the QP samples, Mv Z + Ev x, Ma Z + Ea x.
        inter: indices of the rows of Mf that are not QP samples (r − 1 per QP period).
    """

    H: np.ndarray
    F: np.ndarray
    D: np.ndarray
    Mf: np.ndarray
    Ef: np.ndarray
    Mv: np.ndarray
    Ev: np.ndarray
    Ma: np.ndarray
    Ea: np.ndarray
    inter: np.ndarray


@functools.lru_cache(maxsize=8)
def z_form(pred: Prediction, alpha: float, beta: float) -> ZForm:
    N, r = pred.N, pred.r
    D = scipy.linalg.solve_triangular(pred.Pzu, np.eye(N), lower=True)
    Mv = pred.Pvu @ D
    Ev = pred.Pvs - Mv @ pred.Pzs
    DtD = D.T @ D
    H = DtD + alpha * (Mv.T @ Mv) + beta * np.eye(N)
    H = 0.5 * (H + H.T)
    F = -DtD @ pred.Pzs + alpha * (Mv.T @ Ev)
    Mf = pred.Pfu @ D
    Ef = pred.Pfs - Mf @ pred.Pzs
    nodes = np.arange(N) * r + r - 1
    Mf[nodes] = np.eye(N)  # exact unit rows at the QP samples
    Ef[nodes] = 0.0
    Ma = pred.Pau @ D
    Ea = pred.Pas - Ma @ pred.Pzs
    inter = np.setdiff1d(np.arange(N * r), nodes)
    return ZForm(H, F, D, Mf, Ef, Mv, Ev, Ma, Ea, inter)


@dataclass(frozen=True, eq=False)
class PreviewLaw:
    """Eq. 18 as a feedback law: u_k = −K x_k + G · Z_ref(k+1 … k+N)."""

    K: np.ndarray
    G: np.ndarray


@functools.lru_cache(maxsize=8)
def eq18_law(pred: Prediction, alpha: float, beta: float) -> PreviewLaw:
    N = pred.N
    Hu = np.eye(N) + beta * pred.Pzu.T @ pred.Pzu + alpha * pred.Pvu.T @ pred.Pvu
    row = np.linalg.solve(Hu, np.eye(N)[:, 0])  # first row of Hu^{-1} (Hu symmetric)
    K = row @ (beta * pred.Pzu.T @ pred.Pzs + alpha * pred.Pvu.T @ pred.Pvs)
    G = beta * (row @ pred.Pzu.T)
    return PreviewLaw(K, G)


# -- the whole walk as one sparse QP (multiple shooting) ----------------------------------------


@dataclass(frozen=True, eq=False)
class SparseQP:
    r"""min ½ zᵀ P z + cᵀ z  s.t.  A z = b,  h_l ≤ G z ≤ h_u.

    Variables, stage by stage (j = 0 … M−1): ``[u_j^x, u_j^y, x_{j+1}^x (3), x_{j+1}^y (3)]``,
    8 per QP period (block-banded KKT).
    """

    P: sp.csc_matrix
    c: np.ndarray
    A: sp.csc_matrix
    b: np.ndarray
    G: sp.csc_matrix
    hl: np.ndarray
    hu: np.ndarray
    M: int

    def jerks(self, z: np.ndarray) -> np.ndarray:
        """(M, 2) jerks of a solution."""
        return z.reshape(self.M, 8)[:, :2]


class _Triplets:
    """(row, column, value) blocks of a sparse matrix, gathered before it is built."""

    def __init__(self) -> None:
        self.rows: list[np.ndarray] = []
        self.cols: list[np.ndarray] = []
        self.vals: list[np.ndarray] = []

    def add(self, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray) -> None:
        self.rows.append(rows)
        self.cols.append(cols)
        self.vals.append(vals)

    def csc(self, shape: tuple[int, int]) -> sp.csc_matrix:
        import scipy.sparse as sp

        return sp.csc_matrix((np.concatenate(self.vals), (np.concatenate(self.rows), np.concatenate(self.cols))),
                             shape=shape)


def whole_walk_qp(pred1: Prediction, criterion: Criterion, x0: np.ndarray, zref: np.ndarray,
                  polygons, M: int, constrained_samples: np.ndarray | None = None) -> SparseQP:
    """The whole walk of M QP periods as one sparse QP.

    Args:
        pred1: prediction with N = 1 (gives A, B, As, Bs of one QP period).
        x0: (3, 2) initial state.
        zref: (M, 2) heuristic reference at the QP samples.
        polygons: :class:`~hwpg_cli.com.pbw.constraints.SupportPolygons`.
        constrained_samples: per control sample of the walk (M·r), whether the ZMP is
            constrained there (default: every sample).
    """
    import scipy.sparse as sp

    h = pred1.h
    A, B = pred1.A, pred1.B
    alpha, beta = criterion.weights
    nv = 8 * M
    iu = np.arange(M) * 8  # u^x index; u^y = iu + 1; x^x = iu + 2 … 4; x^y = iu + 5 … 7
    # Cost: ½ u² + α/2 ċ² + β/2 (C x − zref)², at the QP samples.
    C = zmp_row(h)
    Q = alpha * np.outer([0, 1, 0], [0, 1, 0]) + beta * np.outer(C, C)
    Pt = _Triplets()
    for ax in range(2):
        Pt.add(iu + ax, iu + ax, np.ones(M))
        base = iu + 2 + 3 * ax
        for a in range(3):
            for b_ in range(3):
                if Q[a, b_] != 0.0:
                    Pt.add(base + a, base + b_, np.full(M, Q[a, b_]))
    P = Pt.csc((nv, nv))
    c = np.zeros(nv)
    for ax in range(2):
        base = iu + 2 + 3 * ax
        c[base] += -beta * zref[:, ax] * C[0]
        c[base + 2] += -beta * zref[:, ax] * C[2]
    # Dynamics: x_{j+1} − A x_j − B u_j = 0.
    Et = _Triplets()
    b = np.zeros(6 * M)
    for ax in range(2):
        for a in range(3):
            row = np.arange(M) * 6 + 3 * ax + a
            Et.add(row, iu + 2 + 3 * ax + a, np.ones(M))
            Et.add(row, iu + ax, np.full(M, -B[a]))
            for b_ in range(3):
                if A[a, b_] != 0.0:
                    Et.add(row[1:], iu[:-1] + 2 + 3 * ax + b_, np.full(M - 1, -A[a, b_]))
            b[3 * ax + a] = A[a] @ x0[:, ax]
    Aeq = Et.csc((6 * M, nv))
    if criterion.constrained:
        # The walk ends at rest: ċ = c̈ = 0 at the last QP sample (both axes).
        last = [iu[-1] + 2 + 3 * ax + a for ax in (0, 1) for a in (1, 2)]
        Aterm = sp.csc_matrix((np.ones(4), (np.arange(4), last)), shape=(4, nv))
        Aeq = sp.vstack((Aeq, Aterm), format="csc")
        b = np.concatenate((b, np.zeros(4)))
    # ZMP at every control sample of period j: C A_s x_j + C B_s u_j (x_0 known).
    G, hl, hu = _zmp_rows(pred1, polygons, M, x0, iu, constrained_samples) if criterion.constrained else (
        sp.csc_matrix((0, nv)), np.zeros(0), np.zeros(0))
    return SparseQP(P, c, Aeq, b, G, hl, hu, M)


def _zmp_rows(pred1: Prediction, polygons, M: int, x0: np.ndarray, iu: np.ndarray,
              constrained: np.ndarray | None):
    import scipy.sparse as sp

    r, h = pred1.r, pred1.h
    C = zmp_row(h)
    CAs = pred1.As.transpose(0, 2, 1) @ C  # (r, 3)
    CBs = pred1.Bs @ C  # (r,)
    n_samples = M * r
    idx = polygons.extended(n_samples)
    j_of = np.arange(n_samples) // r
    s_of = np.arange(n_samples) % r
    keep = np.ones(n_samples, bool) if constrained is None else constrained[:n_samples]
    Gt = _Triplets()
    lo, hi = [], []
    nrow = 0
    for poly_i, poly in enumerate(polygons.polygons):
        samples = np.nonzero((idx == poly_i) & keep)[0]
        if samples.size == 0:
            continue
        j, s = j_of[samples], s_of[samples]
        if poly.is_box:
            pairs = [((1.0, 0.0), poly.box[0], poly.box[1]), ((0.0, 1.0), poly.box[2], poly.box[3])]
        else:
            pairs = [(tuple(n), -np.inf, b) for n, b in zip(poly.normals, poly.offsets)]
        for (nx, ny), l_, u_ in pairs:
            row = nrow + np.arange(samples.size)
            nrow += samples.size
            const = np.zeros(samples.size)
            for ax, w in ((0, nx), (1, ny)):
                if w == 0.0:
                    continue
                # u_j term
                Gt.add(row, iu[j] + ax, w * CBs[s])
                # x_j term: x_j is a variable of stage j-1 for j >= 1, x0 for j = 0
                first = j == 0
                const[first] += w * (CAs[s[first]] @ x0[:, ax])
                for a in range(3):
                    sel = ~first
                    Gt.add(row[sel], iu[j[sel] - 1] + 2 + 3 * ax + a, w * CAs[s[sel], a])
            lo.append(l_ - const)
            hi.append(u_ - const)
    nv = 8 * M
    if nrow == 0:
        return sp.csc_matrix((0, nv)), np.zeros(0), np.zeros(0)
    G = Gt.csc((nrow, nv))
    return G, np.concatenate(lo), np.concatenate(hi)
