r"""Solving the PBW QPs: the receding horizon and the whole walk, behind one small registry.

Two ways to cover a walk of M QP periods:

- **receding horizon** (jrl-walkgen's ZMPQPWithConstraint): one QP of N periods per
  QP period, of which only the first jerk is applied. Backends: ``daqp``
  (structured, the default), ``quadprog`` and ``proxsuite`` (generic dense, for
  comparison).
- **whole walk**: one QP over the M periods. Backends: ``banded`` (the default: the
  B-spline form of :mod:`~hwpg_cli.com.pbw.banded`, a dual active set on a banded
  Hessian factored once, which hands the walks it does not fit to piqp), and on the
  sparse multiple-shooting form (states and jerks as variables, banded KKT system)
  ``piqp``, ``clarabel``, ``osqp``, ``proxsuite``.

The structured receding backend (:class:`DaqpReceding`) exploits:

1. the change of variables X ↔ Z (:func:`~hwpg_cli.com.pbw.formulation.z_form`): the
   Hessian is constant, so daqp factors it **once**, and the ZMP constraints at the
   QP samples are simple bounds (the inner control samples: rows of a constant matrix);
2. the unconstrained optimum Z_c = −H⁻¹(F x − β Z_ref), computed for every QP at once:
   daqp solves for Z − Z_c with a zero linear term, so that only its bounds change from
   one QP to the next (updating daqp's linear term costs five times more);
3. **x/y separability**: with every polygon replaced by its bounding box the QP splits
   into two QPs of N variables with the same Hessian. If the two solutions satisfy
   the true polygons (the hull slabs of double support, turned feet) they are the
   optimum of the full QP (its feasible set is smaller and contains them); if not,
   the coupled QP of 2N variables with every edge direction of the walk as a
   constraint row (constant matrix, bounds ±∞ where a polygon lacks that edge) is
   solved instead, and used for the next QPs as long as a direction is active;
4. **warm start by shifting the active set** one QP sample: the constraints active at
   sample k+1 of QP k are the guess for sample k of QP k+1 (about one iteration per QP).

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

from hwpg_cli.com.pbw import banded
from hwpg_cli.com.pbw.constraints import SupportPolygons
from hwpg_cli.com.pbw.formulation import Criterion, Prediction, SparseQP, eq18_law, prediction, whole_walk_qp, z_form
from hwpg_cli.errors import HwpgError, PlanRejected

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
        T: control period [s]; r: control periods per QP period; N: horizon [QP periods];
            h: z_c / g [s²]. ``pred`` is the prediction matrices over the horizon, built when
            first asked for (the whole-walk forms do not need them).
        criterion: eq. 18/19/20 and weights.
        polygons: the support polygons per control sample.
        zref: (samples, 2) the heuristic ZMP at every control sample (sample k at (k+1)·T),
            at least (M + N)·r samples long (held constant past the walk).
        x0: (3, 2) initial CoM state.
        M: QP periods to plan.
        every_sample: constrain the ZMP at every control sample (else only at the QP samples).
        offset: control samples of the timeline before the first QP period (they stand still);
            sample k of the walk is sample k + offset of the timeline.
    """

    T: float
    r: int
    N: int
    h: float
    criterion: Criterion
    polygons: SupportPolygons
    zref: np.ndarray
    x0: np.ndarray
    M: int
    every_sample: bool = True
    offset: int = 0

    @property
    def pred(self) -> Prediction:
        return prediction(self.T, self.r, self.N, self.h)  # cached

    def node_ref(self, start: int, count: int) -> np.ndarray:
        """Heuristic ZMP (count, 2) at the QP samples start+1 … start+count (sample j at control sample j·r − 1)."""
        return self.zref[(np.arange(start + 1, start + count + 1) * self.r) - 1]

    def constrained(self, samples: int) -> np.ndarray:
        """Whether each control sample is a constrained one."""
        if self.every_sample:
            return np.ones(samples, bool)
        return (np.arange(samples) % self.r) == self.r - 1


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
DEFAULT_BACKEND = {"receding": "daqp", "whole": "banded"}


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
        raise UnknownSolver(name, mode, tuple(sorted(n for m, n in BACKENDS if m == mode)))
    return b


class UnknownSolver(LookupError):
    """No backend of that name solves that form (``known``: the ones that do)."""

    def __init__(self, name: str, mode: str, known: tuple[str, ...]):
        super().__init__(f"solver {name!r} does not solve the {mode} form (expected one of {', '.join(known)})")
        self.name, self.mode, self.known = name, mode, known


# -- infeasibility ------------------------------------------------------------------------------


def rejected(walk: Walk, qp_start: float | None, sample: int, why: str = "") -> PlanRejected:
    """The PlanRejected of an infeasible walk: when the ZMP can no longer stay inside, and the step there."""
    T = walk.T
    idx = walk.polygons.extended(sample + 1)[sample]
    phase = walk.polygons.polygons[idx].phase
    planned = f" (QP planned at t = {qp_start + walk.offset * T:.3f} s)" if qp_start is not None else ""
    hint = why or ("steps too long or too quick for the horizon, or margins too large: lengthen "
                   ":singlesupporttime or :setpbwconstraint N, shorten the steps, lower :setpbwconstraint XY")
    t = (sample + walk.offset + 1) * T
    return PlanRejected(f"PBW: the ZMP cannot stay inside the support polygon at t = {t:.3f} s, "
                        f"step {phase.step}: {phase.text}{planned} — {hint}")


# -- the receding horizon ---------------------------------------------------------------------

BIG = 1e30  # daqp's "no bound"


class _Tables:
    """Everything the receding QPs need, precomputed for all QP periods of the walk at once.

    Horizon of QP k: QP samples k+1 … k+N (control samples (k+i)·r − 1) and, when every control
    sample is constrained, the r − 1 control samples inside each QP period. (Constraining only the
    first QP period's inner samples, the only ones executed, is not enough: the jerk is constant over
    a QP period, so an inner sample that starts a new support phase ties the ZMP of the QP sample
    before it to the new polygon; a plan that did not see that row can lead to an infeasible QP.)
    """

    def __init__(self, walk: Walk):
        p, M, r, N = walk.pred, walk.M, walk.pred.r, walk.pred.N
        alpha, beta = walk.criterion.weights
        self.walk, self.M, self.N, self.r = walk, M, N, r
        self.zf = zf = z_form(p, alpha, beta)
        samples = (M + N) * r
        polys = walk.polygons
        idx = polys.extended(samples)
        boxes = polys.boxes(samples)
        self.node_f = (np.arange(M)[:, None] + np.arange(N)[None, :]) * r + r - 1  # (M, N)
        inner = zf.inter if walk.every_sample else np.zeros(0, dtype=int)  # rows of Mf inside the periods
        self.ni = inner.size
        self.inter_f = np.arange(M)[:, None] * r + inner[None, :]  # (M, ni)
        nb, ib = boxes[self.node_f], boxes[self.inter_f]
        self.lo_node = [np.ascontiguousarray(nb[:, :, 2 * a]) for a in (0, 1)]
        self.hi_node = [np.ascontiguousarray(nb[:, :, 2 * a + 1]) for a in (0, 1)]
        self.lo_int = [ib[:, :, 2 * a] for a in (0, 1)]
        self.hi_int = [ib[:, :, 2 * a + 1] for a in (0, 1)]
        self.Mi, self.Ei = zf.Mf[inner], zf.Ef[inner]
        # The unconstrained optimum Z_c = −H⁻¹(F x − β Z_ref) = Z_u(k) − G x, for every QP at once: the
        # QP is solved for Z − Z_c, with a zero linear term (daqp then only updates its bounds).
        Hinv = np.linalg.inv(zf.H)
        Hinv = 0.5 * (Hinv + Hinv.T)
        self.G = Hinv @ zf.F
        ref = walk.node_ref(0, M + N)
        win = np.lib.stride_tricks.sliding_window_view(ref, N, axis=0)[:M]  # (M, 2, N)
        self.zu = [np.ascontiguousarray(beta * win[:, a, :] @ Hinv) for a in (0, 1)]
        self.final_from = M - N  # QP k >= this sees the end of the plan (rest at node M)
        self.constrained = walk.criterion.constrained
        # The true polygons where they are not their bounding box (coupling check).
        isbox = np.array([q.is_box for q in polys.polygons])[idx]
        self.nonbox_node = ~isbox[self.node_f]
        self.nonbox_int = ~isbox[self.inter_f]
        self.idx = idx
        self.dirs = polys.directions()
        if self.dirs.shape[0]:
            db = polys.direction_bounds(self.dirs)[idx]  # (samples, d, 2)
            self.dir_lo = np.where(np.isfinite(db[:, :, 0]), db[:, :, 0], -BIG)
            self.dir_hi = np.where(np.isfinite(db[:, :, 1]), db[:, :, 1], BIG)
        self.u_gain, self.c0 = zf.D[0, 0], p.Pzs[0]
        # Both axes stacked, for the separable QPs: (M, 2, ·).
        self.lo_node2 = np.stack(self.lo_node, axis=1)
        self.hi_node2 = np.stack(self.hi_node, axis=1)
        self.lo_int2 = np.ascontiguousarray(np.stack(self.lo_int, axis=1))
        self.hi_int2 = np.ascontiguousarray(np.stack(self.hi_int, axis=1))
        self.zu2 = np.stack(self.zu, axis=1)
        self.MiT, self.EiT = np.ascontiguousarray(self.Mi.T), np.ascontiguousarray(self.Ei.T)
        self.nonbox_any = self.nonbox_node.any(axis=1) | self.nonbox_int.any(axis=1)
        self.nb_node = [np.nonzero(row)[0] for row in self.nonbox_node]
        self.nb_int = [np.nonzero(row)[0] for row in self.nonbox_int]
        # The edges of each polygon that are not axes (the bounding box takes care of the others).
        extra = [[(n, b) for n, b in zip(q.normals, q.offsets) if not (n == 0.0).any()] for q in polys.polygons]
        E2 = max(1, max(len(e) for e in extra))
        self.xn = np.zeros((len(extra), E2, 2))
        self.xb = np.full((len(extra), E2), np.inf)
        for i, e in enumerate(extra):
            for j, (n, b) in enumerate(e):
                self.xn[i, j], self.xb[i, j] = n, b

    def violation(self, k: int, z0: np.ndarray, z1: np.ndarray, x: np.ndarray) -> float:
        """Largest excursion [m] of QP k's ZMPs (x: z0, y: z1) outside the edges that are not axes."""
        worst = -np.inf
        sel = self.nb_node[k]
        if sel.size:
            pi = self.idx[self.node_f[k, sel]]
            v = self.xn[pi, :, 0] * z0[sel, None] + self.xn[pi, :, 1] * z1[sel, None] - self.xb[pi]
            worst = v.max()
        sel = self.nb_int[k]
        if sel.size:
            p = self.Mi[sel] @ np.column_stack((z0, z1)) + self.Ei[sel] @ x
            pi = self.idx[self.inter_f[k, sel]]
            v = self.xn[pi, :, 0] * p[:, :1] + self.xn[pi, :, 1] * p[:, 1:] - self.xb[pi]
            worst = max(worst, v.max())
        return float(worst)


class _ZModel:
    """One daqp workspace: the horizon QP in the Z form for one axis, or for both (coupled).

    Rows: bounds on the QP-sample ZMPs (N per axis) | the inner control samples of the QP periods
    (N·(r − 1) per axis) | coupled only: every edge direction of the walk that is not an axis, at the QP
    samples and the inner samples | final only: velocity and acceleration at every QP sample (N + N
    per axis), the pair at the plan's end held to 0 (equality), the others free.
    """

    def __init__(self, t: _Tables, axes: tuple[int, ...], final: bool):
        import daqp

        self.t, self.axes, self.final = t, axes, final
        N, ni, zf = t.N, t.ni, t.zf
        na = len(axes)
        nd = t.dirs.shape[0] if na == 2 else 0
        n = N * na

        def place(mat: np.ndarray, a: int) -> np.ndarray:
            out = np.zeros((mat.shape[0], n))
            out[:, a * N:(a + 1) * N] = mat
            return out

        rows = [place(t.Mi, a) for a in range(na)]
        self.blocks: list[tuple[int, int, int]] = [(a * N, N, 1) for a in range(na)]  # (start, length, shift)
        pos = n
        for _ in range(na):
            self.blocks.append((pos, ni, t.r - 1))
            pos += ni
        for j in range(nd):
            d = t.dirs[j]
            rows.append(np.hstack((d[0] * np.eye(N), d[1] * np.eye(N))))
            rows.append(np.hstack((d[0] * t.Mi, d[1] * t.Mi)))
            self.blocks += [(pos, N, 1), (pos + N, ni, t.r - 1)]
            pos += N + ni
        self.final_start = pos
        if final:
            for a in range(na):
                rows += [place(zf.Mv, a), place(zf.Ma, a)]
                self.blocks += [(pos, 2 * N, 0)]
                pos += 2 * N
        A = np.ascontiguousarray(np.vstack(rows)) if rows else np.zeros((0, n))
        self.m = pos
        H = zf.H if na == 1 else scipy.linalg.block_diag(zf.H, zf.H)
        self.model = daqp.Model()
        self.model.settings = {"primal_tol": PRIMAL_TOL}
        self.sense = np.zeros(pos, dtype=np.int32)
        self.lo, self.hi = np.full(pos, -BIG), np.full(pos, BIG)
        flag, _ = self.model.setup(H, np.zeros(n), A, self.hi, self.lo, self.sense)
        if flag < 0:
            raise RuntimeError(f"daqp setup failed ({flag})")
        self.model.settings = {"primal_tol": PRIMAL_TOL}
        self.nd = nd

    def fill(self, k: int, x: np.ndarray) -> np.ndarray:
        """Bounds of QP k, from the state x (3, 2), on Z − Z_c; returns the unconstrained optimum Z_c."""
        t, N, ni = self.t, self.t.N, self.t.ni
        lo, hi = self.lo, self.hi
        zc = {a: t.zu[a][k] - t.G @ x[:, a] for a in self.axes}
        pos = 0
        for a in self.axes:
            lo[pos:pos + N], hi[pos:pos + N] = t.lo_node[a][k] - zc[a], t.hi_node[a][k] - zc[a]
            pos += N
        for a in self.axes:
            if ni:
                off = t.Mi @ zc[a] + t.Ei @ x[:, a]
                lo[pos:pos + ni], hi[pos:pos + ni] = t.lo_int[a][k] - off, t.hi_int[a][k] - off
            pos += ni
        for j in range(self.nd):
            d = t.dirs[j]
            zd = d[0] * zc[0] + d[1] * zc[1]
            lo[pos:pos + N], hi[pos:pos + N] = t.dir_lo[t.node_f[k], j] - zd, t.dir_hi[t.node_f[k], j] - zd
            pos += N
            if ni:
                off = t.Mi @ zd + t.Ei @ (d[0] * x[:, 0] + d[1] * x[:, 1])
                lo[pos:pos + ni] = t.dir_lo[t.inter_f[k], j] - off
                hi[pos:pos + ni] = t.dir_hi[t.inter_f[k], j] - off
            pos += ni
        if self.final:
            jj = t.M - k - 1  # the plan's last QP sample, in this horizon
            self.sense[pos:] = 0
            lo[pos:], hi[pos:] = -BIG, BIG
            for a in self.axes:
                for Mr, E in ((t.zf.Mv, t.zf.Ev), (t.zf.Ma, t.zf.Ea)):
                    v = -(Mr[jj] @ zc[a] + E[jj] @ x[:, a])
                    lo[pos + jj] = hi[pos + jj] = v
                    self.sense[pos + jj] = 5
                    pos += N
        return np.concatenate([zc[a] for a in self.axes]) if len(self.axes) > 1 else zc[self.axes[0]]

    def solve(self, zc: np.ndarray):
        """Solve QP k (after :meth:`fill`): returns Z, exit flag, multipliers, iterations."""
        m = self.model
        m.update(bupper=self.hi, blower=self.lo, sense=self.sense)
        z, _, flag, info = m.solve()
        it = info["iterations"]
        if flag < 0:  # cycling, a bad guessed working set, iteration limit, or infeasible: again, cold
            cold = np.where(self.sense == 5, 5, 0).astype(np.int32)
            m.update(bupper=self.hi, blower=self.lo, sense=cold)
            z, _, flag, info = m.solve()
            it += info["iterations"]
        return z + zc, flag, info["lam"], it

    def shift(self, lam: np.ndarray) -> None:
        """The next QP's working set: this one's, one QP sample earlier."""
        act = np.where(lam > 0, 1, np.where(lam < 0, 3, 0)).astype(np.int32)
        self.set_shifted(act)

    def set_shifted(self, act: np.ndarray) -> None:
        s = self.sense
        for start, length, step in self.blocks:
            if not length:
                continue
            if step:
                s[start:start + length - step] = act[start + step:start + length]
                s[start + length - step:start + length] = 0
            else:
                s[start:start + length] = 0

    def active_dirs(self, lam: np.ndarray) -> int:
        N, ni, na = self.t.N, self.t.ni, len(self.axes)
        start = na * (N + ni)
        return int(np.count_nonzero(lam[start:start + self.nd * (N + ni)]))

    def active_zmp(self, lam: np.ndarray) -> int:
        return int(np.count_nonzero(lam[: self.final_start]))


class _AxisPair:
    """The two separable QPs (x and y: same Hessian, one daqp workspace each), filled together.

    Rows per axis: bounds on the QP-sample ZMPs (N) | the inner control samples (N·(r − 1)) | final
    only: velocity and acceleration at every QP sample (N + N), the pair at the plan's end held to 0.
    """

    def __init__(self, t: _Tables, final: bool):
        import daqp

        self.t, self.final = t, final
        N, zf = t.N, t.zf
        rows = [t.Mi] + ([zf.Mv, zf.Ma] if final else [])
        A = np.ascontiguousarray(np.vstack(rows))
        self.m = m = N + A.shape[0]
        self.lo, self.hi = np.full((2, m), -BIG), np.full((2, m), BIG)
        self.sense = np.zeros((2, m), dtype=np.int32)
        self.models = []
        for a in (0, 1):
            mod = daqp.Model()
            mod.settings = {"primal_tol": PRIMAL_TOL}
            flag, _ = mod.setup(zf.H, np.zeros(N), A, self.hi[a], self.lo[a], self.sense[a])
            if flag < 0:
                raise RuntimeError(f"daqp setup failed ({flag})")
            mod.settings = {"primal_tol": PRIMAL_TOL}  # again: daqp < 0.11 resets them in setup()
            self.models.append(mod)
        self.zc = np.zeros((2, N))

    def fill(self, k: int, x: np.ndarray) -> None:
        """Bounds of QP k (both axes) on Z − Z_c, Z_c the unconstrained optimum."""
        t, N, ni = self.t, self.t.N, self.t.ni
        zc = self.zc
        np.subtract(t.zu2[k], (t.G @ x).T, out=zc)
        np.subtract(t.lo_node2[k], zc, out=self.lo[:, :N])
        np.subtract(t.hi_node2[k], zc, out=self.hi[:, :N])
        if ni:
            off = zc @ t.MiT + x.T @ t.EiT
            np.subtract(t.lo_int2[k], off, out=self.lo[:, N:N + ni])
            np.subtract(t.hi_int2[k], off, out=self.hi[:, N:N + ni])
        if self.final:
            jj = t.M - k - 1  # the plan's last QP sample, in this horizon
            base = N + ni
            self.sense[:, base:] = 0
            self.lo[:, base:], self.hi[:, base:] = -BIG, BIG
            for r0, Mr, E in ((base, t.zf.Mv, t.zf.Ev), (base + N, t.zf.Ma, t.zf.Ea)):
                v = -(zc @ Mr[jj] + E[jj] @ x)
                self.lo[:, r0 + jj] = v
                self.hi[:, r0 + jj] = v
                self.sense[:, r0 + jj] = 5

    def solve(self, a: int):
        """Solve axis a (after :meth:`fill`): Z, exit flag, multipliers, iterations."""
        m = self.models[a]
        m.update(bupper=self.hi[a], blower=self.lo[a], sense=self.sense[a])
        z, _, flag, info = m.solve()
        it = info["iterations"]
        if flag < 0:  # cycling, a bad guessed working set, iteration limit, or infeasible: again, cold
            cold = np.where(self.sense[a] == 5, 5, 0).astype(np.int32)
            m.update(bupper=self.hi[a], blower=self.lo[a], sense=cold)
            z, _, flag, info = m.solve()
            it += info["iterations"]
        z += self.zc[a]
        return z, flag, info["lam"], it

    def shift(self, lams: np.ndarray) -> None:
        """Next QP's working sets: these, one QP sample earlier."""
        N, ni, r = self.t.N, self.t.ni, self.t.r
        act = (lams > 0).astype(np.int32)
        act[lams < 0] = 3
        s = self.sense
        s[:, :N - 1] = act[:, 1:N]
        s[:, N - 1] = 0
        if ni:
            s[:, N:N + ni - (r - 1)] = act[:, N + r - 1:N + ni]
            s[:, N + ni - (r - 1):N + ni] = 0
        s[:, N + ni:] = 0


class DaqpReceding:
    """The structured receding horizon on daqp (see the module docstring)."""

    def __init__(self, walk: Walk):
        self.walk = walk
        self.t = _Tables(walk)
        self.models: dict[bool, _ZModel] = {}
        self.pairs: dict[bool, _AxisPair] = {}

    def model(self, final: bool) -> _ZModel:
        """The coupled (x and y together) model, built when first needed."""
        m = self.models.get(final)
        if m is None:
            m = self.models[final] = _ZModel(self.t, (0, 1), final)
        return m

    def pair(self, final: bool) -> _AxisPair:
        p = self.pairs.get(final)
        if p is None:
            p = self.pairs[final] = _AxisPair(self.t, final)
            if final and False in self.pairs:  # start from the main pair's working sets
                prev = self.pairs[False]
                p.sense[:, : prev.m] = prev.sense
        return p

    def run(self) -> tuple[np.ndarray, SolveStats]:
        walk, t = self.walk, self.t
        p, M, N, ni = walk.pred, walk.M, t.N, t.ni
        A, B = p.A, p.B
        stats = SolveStats("daqp", "receding")
        active = np.zeros(M, dtype=np.int32)
        x = walk.x0.copy()
        jerks = np.empty((M, 2))
        sticky = False
        coupling = t.dirs.shape[0] > 0
        for k in range(M):
            final = k >= t.final_from
            coupled = sticky
            if not coupled:
                pair = self.pair(final)
                pair.fill(k, x)
                z0, flag0, lam0, it0 = pair.solve(0)
                z1, flag1, lam1, it1 = pair.solve(1)
                stats.qps += 2
                stats.iterations += it0 + it1
                if flag0 < 0 or flag1 < 0:
                    raise self._infeasible(k, x)
                if coupling and t.nonbox_any[k] and t.violation(k, z0, z1, x) > COUPLING_TOL:
                    coupled = True
                else:
                    lams = np.vstack((lam0, lam1))
                    pair.shift(lams)
                    jerks[k, 0] = t.u_gain * (z0[0] - t.c0 @ x[:, 0])
                    jerks[k, 1] = t.u_gain * (z1[0] - t.c0 @ x[:, 1])
                    active[k] = np.count_nonzero(lams[:, : N + ni])
            if coupled:
                m = self.model(final)
                if not sticky:  # start from the separable working sets (bounds)
                    pair = self.pair(final)
                    m.sense[:N], m.sense[N:2 * N] = pair.sense[0, :N], pair.sense[1, :N]
                z, flag, lam, it = m.solve(m.fill(k, x))
                stats.qps += 1
                stats.coupled += 1
                stats.iterations += it
                if flag < 0:
                    raise self._infeasible(k, x)
                m.shift(lam)
                jerks[k, 0] = t.u_gain * (z[0] - t.c0 @ x[:, 0])
                jerks[k, 1] = t.u_gain * (z[N] - t.c0 @ x[:, 1])
                pair = self.pair(final)
                lam2 = np.zeros((2, pair.m))
                lam2[0, :N], lam2[1, :N] = lam[:N], lam[N:2 * N]
                lam2[0, N:N + ni], lam2[1, N:N + ni] = lam[2 * N:2 * N + ni], lam[2 * N + ni:2 * N + 2 * ni]
                pair.shift(lam2)
                active[k] = m.active_zmp(lam)
                sticky = m.active_dirs(lam) > 0
            x = A @ x + B[:, None] * jerks[k]
        stats.active = active
        return jerks, stats

    def _infeasible(self, k: int, x: np.ndarray) -> PlanRejected:
        return receding_infeasible(self.walk, k, x)


def receding_infeasible(walk: Walk, k: int, x: np.ndarray) -> PlanRejected:
    """The rejection of horizon QP k: the first sample from which the constraints cannot hold."""
    sample = first_infeasible_sample(walk, k, x)
    if sample is None:
        return rejected(walk, k * walk.pred.Tqp, walk.M * walk.pred.r - 1,
                        "the CoM cannot come to rest at the end of the plan")
    return rejected(walk, k * walk.pred.Tqp, sample)


# -- generic dense form of one horizon QP (comparison backends, infeasibility search) ------------


def coupled_qp(walk: Walk, k: int, x: np.ndarray, upto: int | None = None, rest: bool = True):
    """The horizon QP of QP period k in the Z form, x and y together, every polygon edge as a row.

    The same QP as :class:`DaqpReceding` solves, written plainly (for the generic backends and the
    infeasibility search). Returns (H, f, G, hi, Aeq, beq): min ½zᵀHz + fᵀz s.t. G z ≤ hi, Aeq z = beq.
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
            H, f, G, hi, Aeq, beq = coupled_qp(walk, k, x)
            z, it = solve_one(state, H, f, G, hi, Aeq, beq)
            if z is None:
                if first_infeasible_sample(walk, k, x) is not None or not _feasible(walk, k, x, N, True):
                    raise receding_infeasible(walk, k, x)
                raise HwpgError(f"PBW: the solver {name} failed on the QP at t = {(k + walk.offset) * p.Tqp:.3f} s "
                                f"(a feasible QP): choose another with :setpbwparameters SOLVER")
            stats.qps += 1
            stats.iterations += it
            for a in range(2):
                jerks[k, a] = zf.D[0, 0] * (z[a * N] - p.Pzs[0] @ x[:, a])
            x = p.A @ x + np.outer(p.B, jerks[k])
        return jerks, stats
    return run


def _quadprog_one(state, H, f, G, hi, Aeq, beq):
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


def _proxsuite_one(state, H, f, G, hi, Aeq, beq):
    import proxsuite

    n, m, me = H.shape[0], G.shape[0], Aeq.shape[0]
    qp = state.get("qp")
    lo = np.full(m, -1e20)
    if qp is None or state["m"] != (m, me):  # the number of rows changed: a new workspace, cold
        qp = proxsuite.proxqp.dense.QP(n, me, m)
        qp.settings.eps_abs = 1e-8
        qp.settings.check_duality_gap = True  # PITFALLS: else a warm start may return the old solution
        qp.init(H, f, Aeq if me else None, beq if me else None, G, lo, hi)
        qp.solve()
        state["qp"], state["m"] = qp, (m, me)
    else:  # warm start from the previous result (copied: update() zeroes qp.results)
        x, y, z = qp.results.x.copy(), qp.results.y.copy(), qp.results.z.copy()
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START
        qp.update(H=None, g=f, A=Aeq if me else None, b=beq if me else None, C=G, l=lo, u=hi)
        qp.solve(x, y, z)
    if qp.results.info.status != proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED:
        return None, 0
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
        pred1 = prediction(walk.T, walk.r, 1, walk.h)
        zref = walk.node_ref(0, walk.M)
        qp = whole_walk_qp(pred1, walk.criterion, walk.x0, zref, walk.polygons, walk.M,
                           walk.constrained(walk.M * walk.r))
        z, it, ok = solve(qp)
        stats = SolveStats(name, "whole", qps=1, iterations=it)
        if not ok:
            raise _whole_infeasible(walk, solve)
        return qp.jerks(z), stats
    return run


def _whole_infeasible(walk: Walk, solve) -> PlanRejected:
    """Bisection on the number of constrained control samples of the whole walk."""
    pred1 = prediction(walk.T, walk.r, 1, walk.h)
    zref = walk.node_ref(0, walk.M)
    n = walk.M * walk.r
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
    s.settings.eps_abs = 1e-9
    s.settings.eps_rel = 1e-10
    # The KKT system with the equality rows (the dynamics) condensed into the Hessian block:
    # the same answer (3e-13) with a smaller factorisation, 24 % faster on listing 3 (docs/pbw.md).
    cond = getattr(getattr(piqp, "KKTSolver", None), "sparse_ldlt_eq_cond", None)
    if cond is not None:
        s.settings.kkt_solver = cond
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
    s.settings.eps_abs = 1e-8
    s.settings.max_iter = 20000
    lo = np.where(np.isfinite(qp.hl), qp.hl, -1e20)
    hi = np.where(np.isfinite(qp.hu), qp.hu, 1e20)
    s.init(qp.P, qp.c, qp.A, qp.b, qp.G, lo, hi)
    s.solve()
    ok = s.results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
    return s.results.x, int(s.results.info.iter), ok


def _banded_whole(walk: Walk) -> tuple[np.ndarray, SolveStats]:
    """The B-spline form on a banded Hessian, dual active set (:mod:`~hwpg_cli.com.pbw.banded`);
    where that does not apply (small β, many binding rows, infeasible) piqp solves the walk."""
    alpha, beta = walk.criterion.weights
    res = None
    if walk.criterion.constrained and banded.applies(beta, walk.M):
        qp = banded.banded_qp(walk.T, walk.r, walk.h, walk.M, alpha, beta, walk.x0, walk.node_ref(0, walk.M),
                              walk.polygons, walk.constrained(walk.M * walk.r))
        res = banded.solve(qp)
    if res is None:
        jerks, stats = _whole("piqp", _piqp)(walk)
        stats.extra["fallback"] = "piqp"
        return jerks, stats
    stats = SolveStats("banded", "whole", qps=1, iterations=res.iterations,
                       active=np.array([res.active], dtype=np.int32))
    return qp.jerks(res.w), stats


register_backend(Backend("banded", "whole", "scipy",
                         "dual active set on the B-spline form, banded Hessian factored once; piqp where it "
                         "does not apply (default)", _banded_whole))
register_backend(Backend("piqp", "whole", "piqp", "interior point, sparse LDLᵀ of the banded KKT",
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
