"""Everything the structured receding horizon needs, precomputed for all QP periods of a walk at once.

:mod:`~hwpg_cli.com.pbw.receding_daqp` solves the QPs from these tables: per QP period the bounds
of the QP-sample and inner-sample ZMPs, the unconstrained optimum in closed form, and the polygon
edges that are not axes (to check whether the separable x/y solutions hold).
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.com.pbw.formulation import z_form
from hwpg_cli.com.pbw.walk import BIG, Walk


class RecedingTables:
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
