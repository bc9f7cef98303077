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

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from hwpg_cli.com.base import ComProblem, ComTrajectory, register_com_generator
from hwpg_cli.com.cart_table import integrate_jerk
from hwpg_cli.com.kajita import cart_table_trajectory
from hwpg_cli.com.pbw.commands import NAME, PbwSettings, read_settings
from hwpg_cli.core.algorithms import Algorithm, register_algorithm
from hwpg_cli.core.context import StageContext
from hwpg_cli.errors import PlanRejected

if TYPE_CHECKING:
    from hwpg_cli.com.pbw.constraints import SupportPolygons
    from hwpg_cli.com.pbw.walk import SolveStats, Walk

#: how far outside its polygon the planned ZMP may be before the plan is refused [m]
ZMP_TOLERANCE = 1e-7


@dataclass(frozen=True, eq=False)
class PbwTrajectory(ComTrajectory):
    """A PBW CoM trajectory, with what its solver did (``stats``)."""

    stats: SolveStats = field(kw_only=True)


@register_com_generator
class PbwQpCom:
    """The CoM whose ZMP a QP keeps inside the support polygons (Wieber 2006; Stasse et al. §6.3).

    Its parameters are its settings; it keeps no state: the solver's statistics come with each result."""

    name = NAME

    def __init__(self, settings: PbwSettings):
        self.settings = settings

    @classmethod
    def from_context(cls, ctx: StageContext) -> PbwQpCom:
        return cls(read_settings(ctx.state, ctx.params.period))

    def generate(self, problem: ComProblem) -> PbwTrajectory:
        if self.settings.horizon == "whole":  # a few banded or sparse factorisations: no BLAS threads to tame
            return self._generate(problem)
        from hwpg_cli.com.pbw.blas import single_thread_blas

        with single_thread_blas():
            return self._generate(problem)

    def _walk(self, problem: ComProblem, polys: SupportPolygons) -> Walk:
        """The QP problem of the walk. The QP samples are laid out so that the last one is the last row (where
        the plan ends at rest); the o < r control samples before the first QP period stand still."""
        from hwpg_cli.com.pbw.formulation import KAJITA_BETA, Criterion
        from hwpg_cli.com.pbw.walk import Walk

        s, m, rows = self.settings, problem.model, problem.timeline.rows
        M = rows // s.r
        o = rows - M * s.r
        need = (M + s.N) * s.r + o
        ref = problem.zmp.xy
        if ref.shape[0] < need:
            ref = np.vstack((ref, np.repeat(ref[-1:], need - ref.shape[0], axis=0)))
        x0 = np.zeros((3, 2))
        x0[0] = problem.com0[:2]
        if s.formulation == "eq18":
            crit = Criterion("eq18", 0.0, KAJITA_BETA)
        else:
            crit = Criterion(s.formulation, s.alpha, s.beta)
        return Walk(m.period, s.r, s.N, m.h, crit, polys.shifted(o), ref[o:], x0, M, s.every_sample, o)

    def _generate(self, problem: ComProblem) -> PbwTrajectory:
        from hwpg_cli.com.pbw.backends import solve_walk
        from hwpg_cli.com.pbw.constraints import support_polygons

        s, m, rows = self.settings, problem.model, problem.timeline.rows
        polys = support_polygons(problem.plan, problem.timeline, problem.sole, s.margins)
        walk = self._walk(problem, polys)
        jerks, stats = solve_walk(walk, s.horizon, s.solver)
        o = walk.offset
        states = np.empty((rows, 3, 2))
        states[:o] = walk.x0
        states[o:] = integrate_jerk(m.period, s.r, walk.x0, jerks)
        zmp = states[:, 0, :] - m.h * states[:, 2, :]
        margin = -polys.violation(zmp)
        if walk.criterion.constrained:
            self._check(margin, polys, o, m.period, stats)
        com = cart_table_trajectory(problem, states, zmp)
        return PbwTrajectory(position=com.position, velocity=com.velocity, acceleration=com.acceleration,
                             yaw=com.yaw, zmp_reference=com.zmp_reference,
                             extra=_datasets(problem, polys, margin, rows, m.period), stats=stats)

    def _check(self, margin: np.ndarray, polys: SupportPolygons, o: int, T: float, stats: SolveStats) -> None:
        """Refuse a solver answer whose ZMP leaves a polygon at a constrained sample (margin [m], > 0 inside)."""
        rows, r = margin.shape[0], self.settings.r
        k = np.arange(rows)
        check = (k >= o) & ((k - o) % r == r - 1) if not self.settings.every_sample else np.ones(rows, bool)
        worst = int(np.argmin(np.where(check, margin, np.inf)))
        if check[worst] and margin[worst] < -ZMP_TOLERANCE:
            phase = polys.polygons[polys.index[worst]].phase
            raise PlanRejected(
                f"PBW: the ZMP leaves the support polygon by {-margin[worst]:.2e} m at "
                f"t = {(worst + 1) * T:.3f} s, step {phase.step}: {phase.text} (the solver "
                f"{stats.backend} is not accurate enough: choose another with "
                f":setpbwparameters SOLVER, or lower the margins)")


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
