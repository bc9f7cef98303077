"""The structured receding horizon on daqp (jrl-walkgen's ZMPQPWithConstraint, solved fast).

One QP of N QP periods per QP period, of which only the first jerk is applied. It exploits:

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

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from hwpg_cli.com.pbw.horizon_qp import receding_infeasible
from hwpg_cli.com.pbw.receding_tables import RecedingTables
from hwpg_cli.com.pbw.walk import BIG, PRIMAL_TOL, SolveStats, Walk

#: a relaxed (bounding-box) solution is accepted when the true polygons hold to this [m]
COUPLING_TOL = 1e-10


class ZModel:
    """One daqp workspace: the horizon QP in the Z form for one axis, or for both (coupled).

    Rows: bounds on the QP-sample ZMPs (N per axis) | the inner control samples of the QP periods
    (N·(r − 1) per axis) | coupled only: every edge direction of the walk that is not an axis, at the QP
    samples and the inner samples | final only: velocity and acceleration at every QP sample (N + N
    per axis), the pair at the plan's end held to 0 (equality), the others free.
    """

    def __init__(self, t: RecedingTables, axes: tuple[int, ...], final: bool):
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


class AxisPair:
    """The two separable QPs (x and y: same Hessian, one daqp workspace each), filled together.

    Rows per axis: bounds on the QP-sample ZMPs (N) | the inner control samples (N·(r − 1)) | final
    only: velocity and acceleration at every QP sample (N + N), the pair at the plan's end held to 0.
    """

    def __init__(self, t: RecedingTables, final: bool):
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


@dataclass
class _Counts:
    """Running totals of one receding run (turned into the frozen SolveStats at its end)."""

    qps: int = 0
    coupled: int = 0
    iterations: int = 0


class DaqpReceding:
    """The structured receding horizon on daqp (see the module docstring)."""

    def __init__(self, walk: Walk):
        self.walk = walk
        self.t = RecedingTables(walk)
        self.models: dict[bool, ZModel] = {}
        self.pairs: dict[bool, AxisPair] = {}
        self.counts = _Counts()

    def model(self, final: bool) -> ZModel:
        """The coupled (x and y together) model, built when first needed."""
        m = self.models.get(final)
        if m is None:
            m = self.models[final] = ZModel(self.t, (0, 1), final)
        return m

    def pair(self, final: bool) -> AxisPair:
        p = self.pairs.get(final)
        if p is None:
            p = self.pairs[final] = AxisPair(self.t, final)
            if final and False in self.pairs:  # start from the main pair's working sets
                prev = self.pairs[False]
                p.sense[:, : prev.m] = prev.sense
        return p

    def run(self) -> tuple[np.ndarray, SolveStats]:
        walk, t = self.walk, self.t
        p, M = walk.pred, walk.M
        A, B = p.A, p.B
        active = np.zeros(M, dtype=np.int32)
        x = walk.x0.copy()
        jerks = np.empty((M, 2))
        sticky = False
        for k in range(M):
            final = k >= t.final_from
            got = None if sticky else self._separable(k, x, final)
            if got is None:
                jerks[k], active[k], sticky = self._coupled(k, x, final, sticky)
            else:
                jerks[k], active[k] = got
            x = A @ x + B[:, None] * jerks[k]
        c = self.counts
        return jerks, SolveStats("daqp", "receding", qps=c.qps, coupled=c.coupled, iterations=c.iterations,
                                 active=active)

    def _separable(self, k: int, x: np.ndarray, final: bool) -> tuple[np.ndarray, int] | None:
        """QP k as two bounding-box QPs (x, y): (jerk (2,), active rows), or None when the true polygons
        do not hold for their solutions (the coupled QP is needed)."""
        t, N, ni = self.t, self.t.N, self.t.ni
        pair = self.pair(final)
        pair.fill(k, x)
        z0, flag0, lam0, it0 = pair.solve(0)
        z1, flag1, lam1, it1 = pair.solve(1)
        self.counts.qps += 2
        self.counts.iterations += it0 + it1
        if flag0 < 0 or flag1 < 0:
            raise receding_infeasible(self.walk, k, x)
        if t.dirs.shape[0] > 0 and t.nonbox_any[k] and t.violation(k, z0, z1, x) > COUPLING_TOL:
            return None
        lams = np.vstack((lam0, lam1))
        pair.shift(lams)
        jerk = np.array([t.u_gain * (z0[0] - t.c0 @ x[:, 0]), t.u_gain * (z1[0] - t.c0 @ x[:, 1])])
        return jerk, int(np.count_nonzero(lams[:, : N + ni]))

    def _coupled(self, k: int, x: np.ndarray, final: bool, sticky: bool) -> tuple[np.ndarray, int, bool]:
        """QP k with x and y together: (jerk (2,), active ZMP rows, whether to stay coupled for QP k + 1)."""
        t, N, ni = self.t, self.t.N, self.t.ni
        m = self.model(final)
        pair = self.pair(final)
        if not sticky:  # start from the separable working sets (bounds)
            m.sense[:N], m.sense[N:2 * N] = pair.sense[0, :N], pair.sense[1, :N]
        z, flag, lam, it = m.solve(m.fill(k, x))
        self.counts.qps += 1
        self.counts.coupled += 1
        self.counts.iterations += it
        if flag < 0:
            raise receding_infeasible(self.walk, k, x)
        m.shift(lam)
        jerk = np.array([t.u_gain * (z[0] - t.c0 @ x[:, 0]), t.u_gain * (z[N] - t.c0 @ x[:, 1])])
        lam2 = np.zeros((2, pair.m))
        lam2[0, :N], lam2[1, :N] = lam[:N], lam[N:2 * N]
        lam2[0, N:N + ni], lam2[1, N:N + ni] = lam[2 * N:2 * N + ni], lam[2 * N + ni:2 * N + 2 * ni]
        pair.shift(lam2)
        return jerk, m.active_zmp(lam), m.active_dirs(lam) > 0


def daqp_receding(walk: Walk) -> tuple[np.ndarray, SolveStats]:
    """The receding horizon of the walk by :class:`DaqpReceding`."""
    return DaqpReceding(walk).run()
