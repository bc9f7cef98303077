"""The PBW problem over a whole walk, what a solver reports about solving it, and how an infeasible walk is refused.

Every solver of :mod:`~hwpg_cli.com.pbw.backends` takes a :class:`Walk` and returns its jerks and a
:class:`SolveStats` (typed, frozen: part of the CoM result, never state of the generator).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hwpg_cli.com.pbw.constraints import SupportPolygons
from hwpg_cli.com.pbw.formulation import Criterion, Prediction, prediction
from hwpg_cli.errors import PlanRejected

#: daqp's primal tolerance (its default 1e-6 lets the ZMP leave the polygon by 1e-6 m)
PRIMAL_TOL = 1e-9
#: daqp's "no bound"
BIG = 1e30


@dataclass(frozen=True, eq=False)
class SolveStats:
    """What a back-end did, for ``benchmarks/pbw_speed.py`` and the tests.

    Attributes:
        backend, mode: which solver, ``"receding"`` or ``"whole"``.
        qps: number of QPs solved (a receding horizon counts each axis or coupled solve once).
        coupled: QPs that needed the coupled (x and y together) form.
        iterations: total solver iterations (None: not reported, the generic back-ends through qpsolvers).
        active: per QP period, how many ZMP constraints were active in its QP (None: not reported).
        solve_time: wall time of the whole stage [s] (setup included).
        fallback_from: the back-end that was chosen and handed the walk to ``backend`` (the banded form
            hands the walks it does not fit to piqp), or None.
    """

    backend: str
    mode: str
    qps: int = 0
    coupled: int = 0
    iterations: int | None = 0
    active: np.ndarray | None = None
    solve_time: float = 0.0
    fallback_from: str | None = None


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
