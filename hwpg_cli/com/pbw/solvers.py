r"""Solving the PBW QPs: the receding horizon and the whole walk, behind one small registry.

Two ways to cover a walk of M QP periods:

- **receding horizon** (jrl-walkgen's ZMPQPWithConstraint): one QP of N periods per
  QP period, of which only the first jerk is applied. Backends: ``daqp``
  (structured, the default), ``quadprog`` and ``proxsuite`` (generic dense, for
  comparison).
- **whole walk**: one sparse QP over the M periods in multiple-shooting form (states
  and jerks as variables, banded KKT system). Backends: ``piqp`` (the default),
  ``clarabel``, ``osqp``, ``proxsuite``.

The structured receding backend (:class:`DaqpReceding`) exploits:

1. the change of variables X ↔ Z (:func:`~hwpg_cli.com.pbw.formulation.z_form`): the
   Hessian is constant, so daqp factors it **once**, and the ZMP constraints at the
   QP samples are simple bounds;
2. **x/y separability**: with every polygon replaced by its bounding box the QP splits
   into two QPs of N variables with the same Hessian. If the two solutions satisfy
   the true polygons (the hull slabs of double support, turned feet) they are the
   optimum of the full QP (its feasible set is smaller and contains them); if not,
   the coupled QP of 2N variables with every edge direction of the walk as a
   constraint row (constant matrix, bounds ±∞ where a polygon lacks that edge) is
   solved instead, and used for the next QPs as long as a direction is active;
3. **warm start by shifting the active set** one QP sample: the constraints active at
   sample k+1 of QP k are the guess for sample k of QP k+1 (about 2 iterations per
   QP instead of 14).

An infeasible QP raises :class:`~hwpg_cli.errors.PlanRejected` (exit 3) naming the
time at which the ZMP can no longer stay inside the polygons and the step there.
"""

from __future__ import annotations

import importlib
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from hwpg_cli.com.pbw.constraints import SupportPolygons
from hwpg_cli.com.pbw.formulation import (Criterion, Prediction, SparseQP, ZForm, eq18_law, prediction,
                                          whole_walk_qp, z_form)
from hwpg_cli.errors import PlanRejected

#: daqp's primal tolerance (its default 1e-6 lets the ZMP leave the polygon by 1e-6 m)
PRIMAL_TOL = 1e-9
#: a relaxed (bounding-box) solution is accepted when the true polygons hold to this [m]
COUPLING_TOL = 1e-10


@dataclass
class SolveStats:
    """What a backend did, for ``benchmarks/pbw_speed.py`` and the tests.

    Attributes:
        backend, mode: which solver, ``"receding"`` or ``"whole"``.
        qps: number of QPs solved (a receding horizon counts each axis or coupled solve once).
        coupled: QPs that needed the coupled (x and y together) form.
        iterations: total solver iterations.
        active: per QP period, how many ZMP constraints were active in its QP.
        solve_time: wall time of the whole stage [s] (setup included).
    """

    backend: str
    mode: str
    qps: int = 0
    coupled: int = 0
    iterations: int = 0
    active: np.ndarray | None = None
    solve_time: float = 0.0
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Walk:
    """A PBW problem over a whole walk.

    Attributes:
        pred: prediction matrices over the horizon (N periods, r control periods each).
        criterion: eq. 18/19/20 and weights.
        polygons: the support polygons per control sample.
        zref: (samples, 2) the heuristic ZMP at every control sample (sample k at (k+1)·T),
            at least (M + N)·r samples long (held constant past the walk).
        x0: (3, 2) initial CoM state.
        M: QP periods to plan.
        every_sample: constrain the ZMP at every control sample (else only at the QP samples).
    """

    pred: Prediction
    criterion: Criterion
    polygons: SupportPolygons
    zref: np.ndarray
    x0: np.ndarray
    M: int
    every_sample: bool = True

    def node_ref(self, start: int, count: int) -> np.ndarray:
        """Heuristic ZMP (count, 2) at the QP samples start+1 … start+count (sample j at control sample j·r − 1)."""
        r = self.pred.r
        return self.zref[(np.arange(start + 1, start + count + 1) * r) - 1]

    def constrained(self, samples: int) -> np.ndarray:
        """Whether each control sample is a constrained one."""
        if self.every_sample:
            return np.ones(samples, bool)
        return (np.arange(samples) % self.pred.r) == self.pred.r - 1


@dataclass(frozen=True)
class Backend:
    """A way to solve the walk.

    Attributes:
        name: the :setpbwparameters SOLVER name.
        mode: ``"receding"`` or ``"whole"``.
        module: the Python module it needs (checked when chosen).
        help: one line for the docs.
        run: ``run(walk) -> (jerks (M, 2), SolveStats)``.
    """

    name: str
    mode: str
    module: str
    help: str
    run: Callable[[Walk], tuple[np.ndarray, SolveStats]]

    def available(self) -> bool:
        try:
            importlib.import_module(self.module)
        except ImportError:
            return False
        return True


BACKENDS: dict[tuple[str, str], Backend] = {}
DEFAULT_BACKEND = {"receding": "daqp", "whole": "piqp"}


def register_backend(b: Backend) -> Backend:
    BACKENDS[(b.mode, b.name)] = b
    return b


def backend_names() -> list[str]:
    return sorted({name for _, name in BACKENDS})


def get_backend(mode: str, name: str) -> Backend:
    """The backend ``name`` for ``mode`` (``"auto"``: the default one)."""
    if name == "auto":
        name = DEFAULT_BACKEND[mode]
    b = BACKENDS.get((mode, name))
    if b is None:
        ok = sorted(n for m, n in BACKENDS if m == mode)
        raise KeyError(f"solver {name!r} does not solve the {mode} form (expected one of {', '.join(ok)})")
    return b


# -- infeasibility ------------------------------------------------------------------------------


def rejected(walk: Walk, qp_start: float | None, sample: int, why: str = "") -> PlanRejected:
    """The PlanRejected of an infeasible walk: when the ZMP can no longer stay inside, and the step there."""
    T = walk.pred.T
    idx = walk.polygons.extended(sample + 1)[sample]
    phase = walk.polygons.polygons[idx].phase
    planned = f" (QP planned at t = {qp_start:.3f} s)" if qp_start is not None else ""
    hint = why or ("steps too long or too quick for the horizon, or margins too large: lengthen "
                   ":singlesupporttime or :setpbwconstraint N, shorten the steps, lower :setpbwconstraint XY")
    return PlanRejected(f"PBW: the ZMP cannot stay inside the support polygon at t = {(sample + 1) * T:.3f} s, "
                        f"step {phase.step}: {phase.text}{planned} — {hint}")


# -- the receding horizon ---------------------------------------------------------------------


class _Horizon:
    """Per-QP data of the receding horizon in the Z form, for all QPs at once where possible."""

    def __init__(self, walk: Walk):
        p, M, r, N = walk.pred, walk.M, walk.pred.r, walk.pred.N
        alpha, beta = walk.criterion.weights
        self.walk, self.zf = walk, z_form(p, alpha, beta)
        self.beta = beta
        samples = (M + N) * r
        boxes = walk.polygons.boxes(samples)  # (samples, 4)
        k = np.arange(M)[:, None]
        self.node_f = (k + np.arange(N)[None, :]) * r + r - 1  # (M, N) control sample of each QP sample
        nb = boxes[self.node_f]  # (M, N, 4)
        self.lo_node = [np.ascontiguousarray(nb[:, :, 0]), np.ascontiguousarray(nb[:, :, 2])]
        self.hi_node = [np.ascontiguousarray(nb[:, :, 1]), np.ascontiguousarray(nb[:, :, 3])]
        self.inter = self.zf.inter if walk.every_sample else np.zeros(0, dtype=int)
        inter_f = k * r + self.inter[None, :]  # (M, ni)
        ib = boxes[inter_f]
        self.lo_int = [ib[:, :, 0], ib[:, :, 2]]
        self.hi_int = [ib[:, :, 1], ib[:, :, 3]]
        self.Mi = self.zf.Mf[self.inter]
        self.Ei = self.zf.Ef[self.inter]
        ref = walk.node_ref(0, M + N)  # (M+N, 2)
        win = np.lib.stride_tricks.sliding_window_view(ref, N, axis=0)[:M]  # (M, 2, N)
        self.mbref = [-beta * win[:, 0, :], -beta * win[:, 1, :]]
        self.terminal = walk.criterion.terminal
        self.u_gain = self.zf.D[0, 0]
        self.c0 = p.Pzs[0]

    def first_jerk(self, z0: float, x: np.ndarray) -> float:
        return self.u_gain * (z0 - self.c0 @ x)


class DaqpReceding:
    """The structured receding horizon on daqp (see the module docstring)."""

    def __init__(self, walk: Walk):
        import daqp

        self.daqp = daqp
        self.walk = walk
        self.h = _Horizon(walk)
        self.N, self.ni = walk.pred.N, self.h.inter.size
        self.models = [self._axis_model() for _ in range(2)]
        self.sense = [np.zeros(self.N + self.ni + 2 * self.h.terminal, dtype=np.int32) for _ in range(2)]
        for s in self.sense:
            s[self.N + self.ni:] = 5
        self.dirs = walk.polygons.directions()
        self.coupled = None  # built when first needed
        self.sticky = False

    # -- models ---------------------------------------------------------------------------------
    def _new_model(self):
        m = self.daqp.Model()
        m.settings = {"primal_tol": PRIMAL_TOL}
        return m

    def _axis_model(self):
        h, N = self.h, self.walk.pred.N
        rows = [h.Mi] + ([h.zf.Mt] if h.terminal else [])
        A = np.ascontiguousarray(np.vstack(rows)) if rows else np.zeros((0, N))
        m = self._new_model()
        nrow = N + A.shape[0]
        sense = np.zeros(nrow, dtype=np.int32)
        if h.terminal:
            sense[-2:] = 5
        flag, _ = m.setup(h.zf.H, np.zeros(N), A, np.full(nrow, 1e9), np.full(nrow, -1e9), sense)
        if flag < 0:
            raise RuntimeError(f"daqp setup failed ({flag})")
        return m

    def _coupled_model(self):
        h, N, ni = self.h, self.N, self.ni
        walk, r = self.walk, self.walk.pred.r
        z = np.zeros
        blocks = [np.hstack((h.Mi, z((ni, N)))), np.hstack((z((ni, N)), h.Mi))]
        # Direction rows at every constrained control sample of the horizon.
        rows_f = np.arange(N * r) if walk.every_sample else np.arange(N) * r + r - 1
        Mf = h.zf.Mf[rows_f]
        self.dir_rows_f = rows_f
        for d in self.dirs:
            blocks.append(np.hstack((d[0] * Mf, d[1] * Mf)))
        if h.terminal:
            blocks.append(np.hstack((h.zf.Mt, z((2, N)))))
            blocks.append(np.hstack((z((2, N)), h.zf.Mt)))
        A = np.ascontiguousarray(np.vstack(blocks))
        H2 = scipy.linalg.block_diag(h.zf.H, h.zf.H)
        m = self._new_model()
        nrow = 2 * N + A.shape[0]
        sense = np.zeros(nrow, dtype=np.int32)
        if h.terminal:
            sense[-4:] = 5
        flag, _ = m.setup(H2, np.zeros(2 * N), A, np.full(nrow, 1e9), np.full(nrow, -1e9), sense)
        if flag < 0:
            raise RuntimeError(f"daqp setup failed ({flag})")
        self.csense = sense
        pb = walk.polygons.direction_bounds(self.dirs)  # (P, d, 2)
        samples = (walk.M + N) * r
        self.dir_lo = pb[:, :, 0][walk.polygons.extended(samples)]  # (samples, d)
        self.dir_hi = pb[:, :, 1][walk.polygons.extended(samples)]
        return m

    # -- one QP ---------------------------------------------------------------------------------
    def _axis_bounds(self, k: int, ax: int, xa: np.ndarray):
        h = self.h
        off = h.Ei @ xa
        lo = [h.lo_node[ax][k], h.lo_int[ax][k] - off]
        hi = [h.hi_node[ax][k], h.hi_int[ax][k] - off]
        if h.terminal:
            t = -(h.zf.Et @ xa)
            lo.append(t), hi.append(t)
        return np.concatenate(lo), np.concatenate(hi)

    def _solve(self, model, f, lo, hi, sense, k):
        model.update(f=f, bupper=hi, blower=lo, sense=sense)
        z, _, flag, info = model.solve()
        it = info["iterations"]
        if flag < 0 and flag != -1:  # cycling, bad working set, iteration limit: retry cold
            cold = np.where(sense == 5, 5, 0).astype(np.int32)
            model.update(f=f, bupper=hi, blower=lo, sense=cold)
            z, _, flag, info = model.solve()
            it += info["iterations"]
        return z, flag, info["lam"], it

    @staticmethod
    def _shift(sense: np.ndarray, lam: np.ndarray, blocks: list[tuple[int, int, int]]) -> None:
        """Next QP's working set: each block (start, length, step) moves ``step`` rows earlier."""
        act = np.where(lam > 0, 1, np.where(lam < 0, 3, 0)).astype(np.int32)
        for start, length, step in blocks:
            seg = act[start:start + length]
            out = sense[start:start + length]
            out[: length - step] = seg[step:]
            out[length - step:] = 0

    def run(self) -> tuple[np.ndarray, SolveStats]:
        walk, h = self.walk, self.h
        p, M, N, ni, r = walk.pred, walk.M, self.N, self.ni, walk.pred.r
        A, B = p.A, p.B
        stats = SolveStats("daqp", "receding")
        active = np.zeros(M, dtype=np.int32)
        x = walk.x0.copy()  # (3, 2)
        jerks = np.empty((M, 2))
        blocks = [(0, N, 1), (N, ni, r - 1)]
        F = h.zf.F
        for k in range(M):
            z2 = None
            if not self.sticky:
                zs, lams = [], []
                for ax in range(2):
                    xa = x[:, ax]
                    f = F @ xa + h.mbref[ax][k]
                    lo, hi = self._axis_bounds(k, ax, xa)
                    z, flag, lam, it = self._solve(self.models[ax], f, lo, hi, self.sense[ax], k)
                    stats.qps += 1
                    stats.iterations += it
                    if flag < 0:
                        raise self._infeasible(k, x)
                    zs.append(z), lams.append(lam)
                if self.dirs.shape[0]:
                    zfine = np.column_stack([h.zf.Mf @ zs[a] + h.zf.Ef @ x[:, a] for a in range(2)])
                    start = k * r
                    if walk.every_sample:
                        viol = walk.polygons.violation(zfine, start)
                    else:
                        sel = np.arange(N) * r + r - 1
                        viol = _violation_at(walk.polygons, zfine[sel], start + sel)
                    if viol.max() > COUPLING_TOL:
                        z2 = "coupled"
                if z2 is None:
                    for ax in range(2):
                        self._shift(self.sense[ax], lams[ax], blocks)
                        jerks[k, ax] = h.first_jerk(zs[ax][0], x[:, ax])
                        active[k] += int(np.count_nonzero(lams[ax][: N + ni]))
            if self.sticky or z2 is not None:
                z, lam = self._solve_coupled(k, x, stats)
                for ax in range(2):
                    jerks[k, ax] = h.first_jerk(z[ax * N], x[:, ax])
                nd = self.dirs.shape[0] * self.dir_rows_f.size
                active[k] = int(np.count_nonzero(lam[: 2 * N + 2 * ni + nd]))
                dir_act = np.count_nonzero(lam[2 * N + 2 * ni: 2 * N + 2 * ni + nd])
                self.sticky = dir_act > 0
                # keep the separable models' working sets in step (shift their last guess)
                for ax in range(2):
                    s = self.sense[ax]
                    s[:N - 1], s[N - 1] = s[1:N].copy(), 0
                    if ni:
                        s[N:N + ni - (r - 1)], s[N + ni - (r - 1):N + ni] = s[N + r - 1:N + ni].copy(), 0
            x = A @ x + np.outer(B, jerks[k])
        stats.active = active
        return jerks, stats

    def _solve_coupled(self, k: int, x: np.ndarray, stats: SolveStats):
        h, N, ni, r = self.h, self.N, self.ni, self.walk.pred.r
        if self.coupled is None:
            self.coupled = self._coupled_model()
        F = h.zf.F
        f = np.concatenate([F @ x[:, a] + h.mbref[a][k] for a in range(2)])
        lo_b = np.concatenate((h.lo_node[0][k], h.lo_node[1][k]))
        hi_b = np.concatenate((h.hi_node[0][k], h.hi_node[1][k]))
        lo, hi = [lo_b], [hi_b]
        for a in range(2):
            off = h.Ei @ x[:, a]
            lo.append(h.lo_int[a][k] - off), hi.append(h.hi_int[a][k] - off)
        fine = k * r + self.dir_rows_f
        Ef = h.zf.Ef[self.dir_rows_f]
        for j, d in enumerate(self.dirs):
            off = Ef @ (d[0] * x[:, 0] + d[1] * x[:, 1])
            lo.append(self.dir_lo[fine, j] - off), hi.append(self.dir_hi[fine, j] - off)
        if h.terminal:
            for a in range(2):
                t = -(h.zf.Et @ x[:, a])
                lo.append(t), hi.append(t)
        lo, hi = np.concatenate(lo), np.concatenate(hi)
        z, flag, lam, it = self._solve(self.coupled, f, lo, hi, self.csense, k)
        stats.qps += 1
        stats.coupled += 1
        stats.iterations += it
        if flag < 0:
            raise self._infeasible(k, x)
        nd = self.dirs.shape[0] * self.dir_rows_f.size
        nf = self.dir_rows_f.size
        step = r if self.walk.every_sample else 1
        blocks = [(0, N, 1), (N, N, 1), (2 * N, ni, r - 1), (2 * N + ni, ni, r - 1)]
        blocks += [(2 * N + 2 * ni + j * nf, nf, step) for j in range(self.dirs.shape[0])]
        self._shift(self.csense, lam, blocks)
        assert nd == nf * self.dirs.shape[0]
        return z, lam

    # -- infeasibility --------------------------------------------------------------------------
    def _infeasible(self, k: int, x: np.ndarray) -> PlanRejected:
        """Find the first sample of the horizon from which the constraints cannot hold."""
        walk = self.walk
        sample = first_infeasible_sample(walk, k, x)
        if sample is None:
            return rejected(walk, k * walk.pred.Tqp, min(k * walk.pred.r + walk.pred.N * walk.pred.r - 1,
                                                         walk.polygons.index.shape[0] - 1),
                            "the CoM cannot come to rest by the end of the horizon (eq. 19's terminal condition)")
        return rejected(walk, k * walk.pred.Tqp, sample)


def _violation_at(polys: SupportPolygons, zmp: np.ndarray, samples: np.ndarray) -> np.ndarray:
    idx = polys.extended(int(samples.max()) + 1)[samples]
    out = np.empty(zmp.shape[0])
    for i, poly in enumerate(polys.polygons):
        sel = idx == i
        if sel.any():
            out[sel] = poly.violation(zmp[sel])
    return out


# -- generic dense form of one horizon QP (comparison backends, infeasibility search) ------------


def coupled_qp(walk: Walk, k: int, x: np.ndarray, upto: int | None = None, terminal: bool | None = None):
    """The horizon QP of QP period k in the Z form, x and y together, every polygon edge as a row.

    Returns (H, f, G, lo, hi, Aeq, beq): min ½zᵀHz + fᵀz s.t. lo ≤ G z ≤ hi, Aeq z = beq.
    ``upto``: only the first ``upto`` QP periods are constrained (infeasibility search).
    """
    p, N, r = walk.pred, walk.pred.N, walk.pred.r
    alpha, beta = walk.criterion.weights
    zf = z_form(p, alpha, beta)
    H = scipy.linalg.block_diag(zf.H, zf.H)
    ref = walk.node_ref(k, N)
    f = np.concatenate([zf.F @ x[:, a] - beta * ref[:, a] for a in range(2)])
    rows_f = np.arange(N * r) if walk.every_sample else np.arange(N) * r + r - 1
    if upto is not None:
        rows_f = rows_f[rows_f < upto * r]
    samples = k * r + rows_f
    idx = walk.polygons.extended(int(samples.max()) + 1 if samples.size else 1)
    G, lo, hi = [], [], []
    for i_row, s in zip(rows_f, samples):
        poly = walk.polygons.polygons[idx[s]]
        for n, b in zip(poly.normals, poly.offsets):
            G.append(np.concatenate((n[0] * zf.Mf[i_row], n[1] * zf.Mf[i_row])))
            hi.append(b - n @ np.array([zf.Ef[i_row] @ x[:, 0], zf.Ef[i_row] @ x[:, 1]]))
            lo.append(-np.inf)
    G = np.array(G).reshape(-1, 2 * N)
    use_term = walk.criterion.terminal if terminal is None else terminal
    if use_term:
        Z = np.zeros((2, N))
        Aeq = np.vstack((np.hstack((zf.Mt, Z)), np.hstack((Z, zf.Mt))))
        beq = np.concatenate((-(zf.Et @ x[:, 0]), -(zf.Et @ x[:, 1])))
    else:
        Aeq, beq = np.zeros((0, 2 * N)), np.zeros(0)
    return H, f, G, np.array(lo), np.array(hi), Aeq, beq


def _feasible(walk: Walk, k: int, x: np.ndarray, upto: int, terminal: bool) -> bool:
    import daqp

    H, f, G, lo, hi, Aeq, beq = coupled_qp(walk, k, x, upto, terminal)
    A = np.vstack((G, Aeq))
    bu = np.concatenate((hi, beq))
    bl = np.concatenate((np.full(hi.size, -1e30), beq))
    sense = np.concatenate((np.zeros(hi.size, dtype=np.int32), np.full(beq.size, 5, dtype=np.int32)))
    _, _, flag, _ = daqp.solve(H, f, A, bu, bl, sense, primal_tol=PRIMAL_TOL)
    return flag >= 0


def first_infeasible_sample(walk: Walk, k: int, x: np.ndarray) -> int | None:
    """The first control sample (walk index) whose constraint makes QP k infeasible, or None if only
    the terminal condition does (bisection on the number of constrained QP periods)."""
    N, r = walk.pred.N, walk.pred.r
    if _feasible(walk, k, x, N, False):
        return None
    lo, hi = 0, N  # feasible with lo periods constrained, infeasible with hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _feasible(walk, k, x, mid, False):
            lo = mid
        else:
            hi = mid
    return k * r + hi * r - 1


# -- receding horizon: generic backends (comparison) ----------------------------------------------


def _generic_receding(name: str, solve_one) -> Callable[[Walk], tuple[np.ndarray, SolveStats]]:
    def run(walk: Walk) -> tuple[np.ndarray, SolveStats]:
        p, M, N = walk.pred, walk.M, walk.pred.N
        alpha, beta = walk.criterion.weights
        zf = z_form(p, alpha, beta)
        stats = SolveStats(name, "receding")
        x = walk.x0.copy()
        jerks = np.empty((M, 2))
        state: dict = {}
        for k in range(M):
            H, f, G, lo, hi, Aeq, beq = coupled_qp(walk, k, x)
            z, it = solve_one(state, H, f, G, lo, hi, Aeq, beq)
            if z is None:
                raise rejected(walk, k * p.Tqp, k * p.r + p.r - 1)
            stats.qps += 1
            stats.iterations += it
            for a in range(2):
                jerks[k, a] = zf.D[0, 0] * (z[a * N] - p.Pzs[0] @ x[:, a])
            x = p.A @ x + np.outer(p.B, jerks[k])
        return jerks, stats
    return run


def _quadprog_one(state, H, f, G, lo, hi, Aeq, beq):
    import quadprog

    if "Rinv" not in state:
        L = np.linalg.cholesky(H)
        state["Rinv"] = scipy.linalg.solve_triangular(L.T, np.eye(H.shape[0]), lower=False)
    C = np.vstack((Aeq, -G)).T
    b = np.concatenate((beq, -hi))
    try:
        z = quadprog.solve_qp(state["Rinv"], -f, C, b, Aeq.shape[0], factorized=True)
    except ValueError:
        return None, 0
    return z[0], int(z[3][0])


def _proxsuite_one(state, H, f, G, lo, hi, Aeq, beq):
    import proxsuite

    n, m, me = H.shape[0], G.shape[0], Aeq.shape[0]
    qp = state.get("qp")
    if qp is None or state["m"] != m:
        qp = proxsuite.proxqp.dense.QP(n, me, m)
        qp.settings.eps_abs = 1e-9
        qp.settings.check_duality_gap = True
        qp.init(H, f, Aeq if me else None, beq if me else None, G, np.full(m, -1e20), hi)
        state["qp"], state["m"] = qp, m
        fresh = True
    else:
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.update(g=f, C=G, u=hi, b=beq if me else None)
        fresh = False
    qp.solve()
    if qp.results.info.status != proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED:
        return None, 0
    del fresh
    return qp.results.x.copy(), int(qp.results.info.iter)


def _daqp_receding(walk: Walk) -> tuple[np.ndarray, SolveStats]:
    return DaqpReceding(walk).run()


def _eq18_receding(walk: Walk) -> tuple[np.ndarray, SolveStats]:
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


register_backend(Backend("daqp", "receding", "daqp",
                         "dual active set, Hessian factored once, active set shifted by one sample (default)",
                         _daqp_receding))
register_backend(Backend("quadprog", "receding", "quadprog", "Goldfarb–Idnani, cold, Cholesky factor given",
                         _generic_receding("quadprog", _quadprog_one)))
register_backend(Backend("proxsuite", "receding", "proxsuite", "proxsuite dense, warm started",
                         _generic_receding("proxsuite", _proxsuite_one)))


# -- the whole walk as one sparse QP ------------------------------------------------------------


def _whole(name: str, solve) -> Callable[[Walk], tuple[np.ndarray, SolveStats]]:
    def run(walk: Walk) -> tuple[np.ndarray, SolveStats]:
        pred1 = prediction(walk.pred.T, walk.pred.r, 1, walk.pred.h)
        zref = walk.node_ref(0, walk.M)
        qp = whole_walk_qp(pred1, walk.criterion, walk.x0, zref, walk.polygons, walk.M,
                           walk.constrained(walk.M * walk.pred.r))
        z, it, ok = solve(qp)
        stats = SolveStats(name, "whole", qps=1, iterations=it)
        if not ok:
            raise _whole_infeasible(walk, solve)
        return qp.jerks(z), stats
    return run


def _whole_infeasible(walk: Walk, solve) -> PlanRejected:
    """Bisection on the number of constrained control samples of the whole walk."""
    pred1 = prediction(walk.pred.T, walk.pred.r, 1, walk.pred.h)
    zref = walk.node_ref(0, walk.M)
    n = walk.M * walk.pred.r
    base = walk.constrained(n)

    def feasible(upto: int) -> bool:
        mask = base & (np.arange(n) < upto)
        qp = whole_walk_qp(pred1, walk.criterion, walk.x0, zref, walk.polygons, walk.M, mask)
        return solve(qp)[2]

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


def _piqp(qp: SparseQP):
    import piqp

    s = piqp.SparseSolver()
    s.settings.eps_abs = 1e-10
    s.settings.eps_rel = 1e-10
    s.setup(qp.P, qp.c, qp.A, qp.b, qp.G, qp.hl, qp.hu)
    status = s.solve()
    ok = status == piqp.PIQP_SOLVED
    return s.result.x, int(s.result.info.iter), ok


def _clarabel(qp: SparseQP):
    import clarabel
    import scipy.sparse as sp

    fin_u = np.isfinite(qp.hu)
    fin_l = np.isfinite(qp.hl)
    Acon = sp.vstack((qp.A, qp.G[fin_u], -qp.G[fin_l]), format="csc")
    b = np.concatenate((qp.b, qp.hu[fin_u], -qp.hl[fin_l]))
    cones = [clarabel.ZeroConeT(qp.A.shape[0]), clarabel.NonnegativeConeT(int(fin_u.sum() + fin_l.sum()))]
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = 1e-10
    sol = clarabel.DefaultSolver(sp.triu(qp.P, format="csc"), qp.c, Acon, b, cones, st).solve()
    ok = str(sol.status) in ("Solved", "SolverStatus.Solved")
    return np.array(sol.x), int(sol.iterations), ok


def _osqp(qp: SparseQP):
    import osqp
    import scipy.sparse as sp

    Acon = sp.vstack((qp.A, qp.G), format="csc")
    lo = np.concatenate((qp.b, qp.hl))
    hi = np.concatenate((qp.b, qp.hu))
    m = osqp.OSQP()
    m.setup(sp.triu(qp.P, format="csc"), qp.c, Acon, lo, hi, verbose=False, eps_abs=1e-9, eps_rel=1e-9,
            max_iter=200000, polishing=True)
    res = m.solve()
    ok = res.info.status_val in (1, 2)
    return res.x, int(res.info.iter), ok


def _proxsuite_sparse(qp: SparseQP):
    import proxsuite

    n, me, m = qp.P.shape[0], qp.A.shape[0], qp.G.shape[0]
    s = proxsuite.proxqp.sparse.QP(n, me, m)
    s.settings.eps_abs = 1e-9
    lo = np.where(np.isfinite(qp.hl), qp.hl, -1e20)
    hi = np.where(np.isfinite(qp.hu), qp.hu, 1e20)
    s.init(qp.P, qp.c, qp.A, qp.b, qp.G, lo, hi)
    s.solve()
    ok = s.results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
    return s.results.x, int(s.results.info.iter), ok


register_backend(Backend("piqp", "whole", "piqp", "interior point, sparse LDLᵀ of the banded KKT (default)",
                         _whole("piqp", _piqp)))
register_backend(Backend("clarabel", "whole", "clarabel", "interior point (conic), sparse", _whole("clarabel",
                                                                                                  _clarabel)))
register_backend(Backend("osqp", "whole", "osqp", "ADMM, sparse, polished", _whole("osqp", _osqp)))
register_backend(Backend("proxsuite", "whole", "proxsuite", "proximal ALM, sparse", _whole("proxsuite",
                                                                                          _proxsuite_sparse)))


def solve_walk(walk: Walk, mode: str, solver: str = "auto") -> tuple[np.ndarray, SolveStats]:
    """Jerks (M, 2) of the walk by ``mode`` (``receding``/``whole``) and ``solver``."""
    t0 = _time.perf_counter()
    if walk.criterion.formulation == "eq18" and mode == "receding":
        jerks, stats = _eq18_receding(walk)
    else:
        jerks, stats = get_backend(mode, solver).run(walk)
    stats.solve_time = _time.perf_counter() - t0
    return jerks, stats
