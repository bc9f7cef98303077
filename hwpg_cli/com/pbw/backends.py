r"""The PBW back-ends, behind one small registry: the receding horizon and the whole walk.

Two ways to cover a walk of M QP periods:

- **receding horizon** (jrl-walkgen's ZMPQPWithConstraint): one QP of N periods per
  QP period, of which only the first jerk is applied. Back-ends: ``daqp`` (hwpg's
  structured one, :mod:`~hwpg_cli.com.pbw.receding_daqp`, the default), ``quadprog`` and
  ``proxsuite`` (the generic dense QP of :func:`~hwpg_cli.com.pbw.horizon_qp.coupled_qp`
  through qpsolvers, for comparison).
- **whole walk**: one QP over the M periods. Back-ends: ``banded`` (the default: hwpg's
  dual active set on the B-spline form, which hands the walks it does not fit to piqp), and
  on the sparse multiple-shooting form, through qpsolvers, ``piqp``, ``clarabel``, ``osqp``,
  ``proxsuite`` (:mod:`~hwpg_cli.com.pbw.whole`).

``pip install hwpg`` installs daqp, piqp and qpsolvers; the test extra adds clarabel. A back-end
whose Python package is missing is refused when the script is read (a located error naming the
package to pip install, exit 2), never tried.
"""

from __future__ import annotations

import dataclasses
import importlib
import time as _time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hwpg_cli.com.pbw.horizon_qp import eq18_receding, generic_receding
from hwpg_cli.com.pbw.receding_daqp import daqp_receding
from hwpg_cli.com.pbw.walk import SolveStats, Walk
from hwpg_cli.com.pbw.whole import banded_whole, generic_whole


@dataclass(frozen=True)
class Backend:
    """A way to solve the walk.

    Attributes:
        name: the :setpbwparameters SOLVER name.
        mode: ``"receding"`` or ``"whole"``.
        modules: the Python modules it needs (checked when chosen); the first is the one to pip install.
        help: one line for the docs.
        run: ``run(walk) -> (jerks (M, 2), SolveStats)``.
    """

    name: str
    mode: str
    modules: tuple[str, ...]
    help: str
    run: Callable[[Walk], tuple[np.ndarray, SolveStats]]

    @property
    def module(self) -> str:
        """The package to pip install for this back-end."""
        return self.modules[0]

    def available(self) -> bool:
        try:
            for m in self.modules:
                importlib.import_module(m)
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


class UnknownSolver(LookupError):
    """No back-end of that name solves that form (``known``: the ones that do)."""

    def __init__(self, name: str, mode: str, known: tuple[str, ...]):
        super().__init__(f"solver {name!r} does not solve the {mode} form (expected one of {', '.join(known)})")
        self.name, self.mode, self.known = name, mode, known


def get_backend(mode: str, name: str) -> Backend:
    """The back-end ``name`` for ``mode`` (``"auto"``: the default one)."""
    if name == "auto":
        name = DEFAULT_BACKEND[mode]
    b = BACKENDS.get((mode, name))
    if b is None:
        raise UnknownSolver(name, mode, tuple(sorted(n for m, n in BACKENDS if m == mode)))
    return b


def solve_walk(walk: Walk, mode: str, solver: str = "auto") -> tuple[np.ndarray, SolveStats]:
    """Jerks (M, 2) of the walk by ``mode`` (``receding``/``whole``) and ``solver``."""
    t0 = _time.perf_counter()
    if walk.criterion.formulation == "eq18" and mode == "receding":
        jerks, stats = eq18_receding(walk)
    else:
        jerks, stats = get_backend(mode, solver).run(walk)
    return jerks, dataclasses.replace(stats, solve_time=_time.perf_counter() - t0)


register_backend(Backend("daqp", "receding", ("daqp",),
                         "dual active set, Hessian factored once, active set shifted by one sample (default)",
                         daqp_receding))
register_backend(Backend("quadprog", "receding", ("quadprog", "qpsolvers"), "Goldfarb–Idnani through qpsolvers",
                         generic_receding("quadprog", "quadprog")))
register_backend(Backend("proxsuite", "receding", ("proxsuite", "qpsolvers"),
                         "proxsuite dense through qpsolvers, warm started",
                         generic_receding("proxsuite", "proxqp", eps_abs=1e-8, backend="dense")))
register_backend(Backend("banded", "whole", ("scipy",),
                         "dual active set on the B-spline form, banded Hessian factored once; piqp where it "
                         "does not apply (default)", banded_whole))
register_backend(Backend("piqp", "whole", ("piqp", "qpsolvers"), "interior point, sparse LDLᵀ of the banded KKT",
                         generic_whole("piqp")))
register_backend(Backend("clarabel", "whole", ("clarabel", "qpsolvers"), "interior point (conic), sparse",
                         generic_whole("clarabel")))
register_backend(Backend("osqp", "whole", ("osqp", "qpsolvers"), "ADMM, sparse, polished", generic_whole("osqp")))
register_backend(Backend("proxsuite", "whole", ("proxsuite", "qpsolvers"), "proximal ALM, sparse",
                         generic_whole("proxsuite")))
