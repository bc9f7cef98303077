"""The PBW CoM generator: Wieber's QP in place of stage 1 (``:SetAlgoForZmpTrajectory PBW``).

Like jrl-walkgen's ZMPQPWithConstraint, it replaces the preview control of
stage 1: the CoM jerk, held constant over each QP period T, is chosen by a
quadratic program whose ZMP stays inside the support polygons. The QP's jerk
is integrated exactly at the control period; its ZMP (what the second,
multibody stage tracks) goes to ``/zmp/reference``, the Kajita heuristic it
is drawn toward (β) to ``/zmp/heuristic``, the polygons to ``/pbw/…``. Its
commands and settings: :mod:`~hwpg_cli.com.pbw.commands`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hwpg_cli.com.base import ComProblem, ComTrajectory, register_com_generator
from hwpg_cli.com.cart_table import integrate_jerk
from hwpg_cli.com.kajita import cart_table_trajectory
from hwpg_cli.com.pbw.commands import NAME, PbwSettings, read_settings
from hwpg_cli.core.algorithms import Algorithm, register_algorithm
from hwpg_cli.errors import PlanRejected

if TYPE_CHECKING:
    from hwpg_cli.com.pbw.constraints import SupportPolygons
    from hwpg_cli.com.pbw.solvers import SolveStats

#: how far outside its polygon the planned ZMP may be before the plan is refused [m]
ZMP_TOLERANCE = 1e-7


@register_com_generator
class PbwQpCom:
    """The CoM whose ZMP a QP keeps inside the support polygons (Wieber 2006; Stasse et al. §6.3)."""

    name = NAME

    def __init__(self, settings: PbwSettings):
        self.settings = settings
        self.stats: SolveStats | None = None  # of the last generate()

    @classmethod
    def from_context(cls, ctx) -> PbwQpCom:
        return cls(read_settings(ctx.state, ctx.params.period))

    def generate(self, problem: ComProblem) -> ComTrajectory:
        if self.settings.horizon == "whole":  # a few banded or sparse factorisations: no BLAS threads to tame
            return self._generate(problem)
        from hwpg_cli.com.pbw.blas import single_thread_blas

        with single_thread_blas():
            return self._generate(problem)

    def _generate(self, problem: ComProblem) -> ComTrajectory:
        from hwpg_cli.com.pbw.constraints import support_polygons
        from hwpg_cli.com.pbw.formulation import KAJITA_BETA, Criterion
        from hwpg_cli.com.pbw.solvers import Walk, solve_walk

        s, m, tl = self.settings, problem.model, problem.timeline
        T, r, N = m.period, s.r, s.N
        h = m.h
        rows = tl.rows
        # The QP samples are laid out so that the last one is the last row (where the plan ends at
        # rest); the o < r control samples before the first QP period stand still.
        M = rows // r
        o = rows - M * r
        polys = support_polygons(problem.plan, tl, problem.sole, s.margins)
        need = (M + N) * r + o
        ref = problem.zmp.xy
        if ref.shape[0] < need:
            ref = np.vstack((ref, np.repeat(ref[-1:], need - ref.shape[0], axis=0)))
        x0 = np.zeros((3, 2))
        x0[0] = problem.com0[:2]
        if s.formulation == "eq18":
            crit = Criterion("eq18", 0.0, KAJITA_BETA)
        else:
            crit = Criterion(s.formulation, s.alpha, s.beta)
        walk = Walk(T, r, N, h, crit, polys.shifted(o), ref[o:], x0, M, s.every_sample, o)
        jerks, stats = solve_walk(walk, s.horizon, s.solver)
        self.stats = stats
        states = np.empty((rows, 3, 2))
        states[:o] = x0
        states[o:] = integrate_jerk(T, r, x0, jerks)
        zmp = states[:, 0, :] - h * states[:, 2, :]
        margin = -polys.violation(zmp)
        if crit.constrained:
            k = np.arange(rows)
            check = (k >= o) & ((k - o) % r == r - 1) if not s.every_sample else np.ones(rows, bool)
            worst = int(np.argmin(np.where(check, margin, np.inf)))
            if check[worst] and margin[worst] < -ZMP_TOLERANCE:
                phase = polys.polygons[polys.index[worst]].phase
                raise PlanRejected(
                    f"PBW: the ZMP leaves the support polygon by {-margin[worst]:.2e} m at "
                    f"t = {(worst + 1) * T:.3f} s, step {phase.step}: {phase.text} (the solver "
                    f"{stats.backend} is not accurate enough: choose another with "
                    f":setpbwparameters SOLVER, or lower the margins)")
        com = cart_table_trajectory(problem, states, zmp)
        return ComTrajectory(position=com.position, velocity=com.velocity, acceleration=com.acceleration,
                             yaw=com.yaw, zmp_reference=com.zmp_reference,
                             extra=_datasets(problem, polys, margin, rows, T))


def _datasets(problem: ComProblem, polys: SupportPolygons, margin: np.ndarray, rows: int, T: float) -> dict:
    """The file datasets of a PBW plan: the heuristic reference, the polygons and the ZMP's margin [m]."""
    verts, counts = polys.vertex_table()
    idx = polys.index[:rows]
    t = (np.arange(rows) + 1) * T
    P = len(polys.polygons)
    t_start = np.full(P, np.nan)
    t_end = np.full(P, np.nan)
    for i in range(P):
        sel = np.nonzero(idx == i)[0]
        if sel.size:
            t_start[i], t_end[i] = t[sel[0]], t[sel[-1]]
    return {
        "zmp/heuristic": (np.array(problem.zmp.xy[:rows]), "m", "world"),
        "pbw/polygons": (verts, "m", "world"),
        "pbw/vertex_count": (counts, "", ""),
        "pbw/polygon_index": (idx.astype(np.int32), "", ""),
        "pbw/polygon_t_start": (t_start, "s", ""),
        "pbw/polygon_t_end": (t_end, "s", ""),
        "pbw/polygon_step": (np.array([p.phase.step for p in polys.polygons], dtype=np.int32), "", ""),
        "pbw/margin": (margin, "m", "world"),
    }


register_algorithm(Algorithm(
    "PBW", "Wieber's QP: the ZMP kept inside the support polygons (:setpbwconstraint, :setpbwparameters), "
           "then the second (multibody) preview stage", com_generator=NAME))
