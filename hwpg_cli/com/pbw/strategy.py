"""The PBW CoM generator: Wieber's QP in place of stage 1 (``:SetAlgoForZmpTrajectory PBW``).

Like jrl-walkgen's ZMPQPWithConstraint, it replaces the preview control of
stage 1: the CoM jerk, held constant over each QP period T, is chosen by a
quadratic program whose ZMP stays inside the support polygons. The QP's jerk
is integrated exactly at the control period; its ZMP (what the second,
multibody stage tracks) goes to ``/zmp/reference``, the Kajita heuristic it
is drawn toward (β) to ``/zmp/heuristic``, the polygons to ``/pbw/…``.

Commands:

- ``:setpbwconstraint XY mx my | T t | N n`` (jrl-walkgen's): total margins on the
  sole, the QP period (the jerk is held constant over it), the horizon in QP periods.
- ``:setpbwparameters FORMULATION eq18|eq19|eq20 | WEIGHTS α β | HORIZON receding|whole
  | SOLVER name | SAMPLES control|qp`` (hwpg's): see ``docs/pbw.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hwpg_cli.com.base import ComProblem, ComTrajectory, register_com_generator
from hwpg_cli.com.kajita import cart_table_trajectory
from hwpg_cli.core.algorithms import Algorithm, register_algorithm

if TYPE_CHECKING:
    from hwpg_cli.com.pbw.constraints import SupportPolygons
    from hwpg_cli.com.pbw.solvers import SolveStats
from hwpg_cli.errors import PlanRejected
from hwpg_cli.language.registry import REGISTRY, Arg, CommandSpec
from hwpg_cli.language.tokens import Location

NAME = "PBW QP"

#: jrl-walkgen's defaults (ZMPQPWithConstraint's constructor)
DEFAULT_MARGINS = (0.04, 0.04)
DEFAULT_T = 0.02
DEFAULT_N = 75
#: eq. 20's weights relative to the jerk's (1): see docs/pbw.md for how they were chosen
DEFAULT_ALPHA = 200.0
DEFAULT_BETA = 1000.0
FORMULATIONS = ("eq18", "eq19", "eq20")
HORIZONS = ("receding", "whole")
SAMPLINGS = ("control", "qp")
MAX_N = 2000
#: how far outside its polygon the planned ZMP may be before the plan is refused [m]
ZMP_TOLERANCE = 1e-7


# -- the commands -------------------------------------------------------------------------------

def _number(cmd: str, key: str, text: str, loc: Location, *, minimum: float | None = None,
            positive: bool = False, integer: bool = False, what: str = "a number") -> float | int:
    try:
        v: float | int = int(text) if integer else float(text)
    except ValueError:
        raise loc.error(f":{cmd} {key}: {text!r} is not {'an integer' if integer else 'a number'} "
                        f"(expected {what})") from None
    if not math.isfinite(v) or (positive and v <= 0) or (minimum is not None and v < minimum):
        raise loc.error(f":{cmd} {key}: {text} is out of range (expected {what})")
    return v


#: keyword → (number of values, parser(text, loc) of one value)
def _constraint_keys():
    c = "setpbwconstraint"
    return {
        "XY": (2, lambda t, loc: _number(c, "XY", t, loc, minimum=0.0, what="total margins mx my ≥ 0 [m]")),
        "T": (1, lambda t, loc: _number(c, "T", t, loc, positive=True,
                                        what="a QP period > 0 [s], a multiple of :samplingperiod")),
        "N": (1, lambda t, loc: _number(c, "N", t, loc, minimum=1, integer=True,
                                        what=f"a horizon of 1 to {MAX_N} QP periods")),
    }


def _parameter_keys():
    c = "setpbwparameters"

    def word(key, choices):
        def parse(t, loc):
            if t.lower() not in choices:
                raise loc.error(f":{c} {key}: unknown value {t!r} (expected one of {', '.join(choices)})")
            return t.lower()
        return parse

    def solver(t, loc):
        from hwpg_cli.com.pbw.solvers import backend_names

        names = ["auto"] + backend_names()
        if t.lower() not in names:
            raise loc.error(f":{c} SOLVER: unknown solver {t!r} (expected one of {', '.join(names)})")
        return t.lower()

    return {
        "FORMULATION": (1, word("FORMULATION", FORMULATIONS)),
        "WEIGHTS": (2, lambda t, loc: _number(c, "WEIGHTS", t, loc, minimum=0.0,
                                              what="weights alpha beta ≥ 0 (the jerk's weight is 1)")),
        "HORIZON": (1, word("HORIZON", HORIZONS)),
        "SOLVER": (1, solver),
        "SAMPLES": (1, word("SAMPLES", SAMPLINGS)),
    }


def _flat_to_dict(flat: tuple, keys: dict) -> dict:
    out, i = {}, 0
    while i < len(flat):
        k = flat[i]
        n = keys[k][0]
        out[k] = tuple(flat[i + 1:i + 1 + n])
        i += 1 + n
    return out


def _dict_to_flat(d: dict, keys: dict) -> tuple:
    out: list = []
    for k in keys:
        if k in d:
            out.append(k)
            out.extend(d[k])
    return tuple(out)


def _keyword_apply(cmd: str, keys_fn):
    """``apply`` of a keyword command: ``KEY values… [KEY values…]``, each error at its token."""
    def apply(state, values: tuple, loc: Location) -> None:
        keys = keys_fn()
        locs = tuple(getattr(state, "arg_locs", ()) or ())

        def at(i: int) -> Location:
            return locs[i] if i < len(locs) else loc

        current = _flat_to_dict(state.values[cmd], keys)
        words = [str(v) for v in values]
        i = 0
        while i < len(words):
            key = words[i].upper()
            if key not in keys:
                raise at(i).error(f":{cmd}: unknown keyword {words[i]!r} (expected {' | '.join(keys)})")
            n, parse = keys[key]
            args = words[i + 1:i + 1 + n]
            got = next((j for j, a in enumerate(args) if a.upper() in keys), len(args))
            if got < n:
                raise at(i).error(f":{cmd} {key} takes {n} value{'s' if n > 1 else ''}, got {got}")
            current[key] = tuple(parse(t, at(i + 1 + j)) for j, t in enumerate(args))
            state.origin[f"{cmd} {key}"] = at(i + 1)
            i += 1 + n
        state.set(cmd, _dict_to_flat(current, keys), loc)
    return apply


_C_DEFAULT = ("XY", *DEFAULT_MARGINS, "T", DEFAULT_T, "N", DEFAULT_N)
_P_DEFAULT = ("FORMULATION", "eq20", "WEIGHTS", DEFAULT_ALPHA, DEFAULT_BETA, "HORIZON", "whole",
              "SOLVER", "auto", "SAMPLES", "control")

REGISTRY.register(CommandSpec(
    name="setpbwconstraint", args=(Arg("XY mx my | T t | N n", str),), repeat=True, default=_C_DEFAULT,
    apply=_keyword_apply("setpbwconstraint", _constraint_keys),
    help="PBW QP (jrl-walkgen's): XY total margins on the sole [m] (0.07: 3.5 cm at the front and at the "
         "back), T period of the QP, over which the jerk is constant [s] (a multiple of :samplingperiod), N horizon "
         "in QP periods"), NAME)
REGISTRY.register(CommandSpec(
    name="setpbwparameters", args=(Arg("FORMULATION f | WEIGHTS alpha beta | HORIZON h | SOLVER s | SAMPLES w", str),),
    repeat=True, default=_P_DEFAULT, apply=_keyword_apply("setpbwparameters", _parameter_keys),
    help="PBW QP (hwpg's): FORMULATION eq18|eq19|eq20 (paper's eqs.), WEIGHTS alpha (CoM velocity) beta "
         "(distance to the heuristic ZMP) of eq. 20 relative to the jerk, HORIZON receding|whole, "
         "SOLVER auto|daqp|banded|piqp|…, SAMPLES control|qp (where the ZMP is constrained); docs/pbw.md"), NAME)


# -- settings -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class PbwSettings:
    """Everything the PBW strategy reads from the script.

    Attributes:
        margins: total margins (mx, my) [m].
        T: QP period [s]; r: control periods per QP period; N: horizon [QP periods].
        formulation, alpha, beta: the criterion.
        horizon: ``"receding"`` or ``"whole"``; solver: backend name or ``"auto"``.
        every_sample: the ZMP is constrained at every control sample (``SAMPLES control``).
    """

    margins: tuple[float, float]
    T: float
    r: int
    N: int
    formulation: str
    alpha: float
    beta: float
    horizon: str
    solver: str
    every_sample: bool


def read_settings(state, period: float) -> PbwSettings:
    """Read and cross-check the PBW commands; errors are located at the command that set the value."""
    c = _flat_to_dict(state.values["setpbwconstraint"], _constraint_keys())
    q = _flat_to_dict(state.values["setpbwparameters"], _parameter_keys())
    T = float(c["T"][0])
    n = T / period
    if abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise state.error("setpbwconstraint T", f":setpbwconstraint T {T:g} is not a multiple of the sampling "
                                                f"period {period:g} s (expected a whole number of control periods, "
                                                f"e.g. {max(1, round(n)) * period:g})")
    N = int(c["N"][0])
    if N > MAX_N:
        raise state.error("setpbwconstraint N", f":setpbwconstraint N {N} is too long (expected at most {MAX_N})")
    horizon, solver = q["HORIZON"][0], q["SOLVER"][0]
    from hwpg_cli.com.pbw.solvers import UnknownSolver, get_backend

    if not (q["FORMULATION"][0] == "eq18" and horizon == "receding"):
        try:
            b = get_backend(horizon, solver)
        except UnknownSolver as exc:
            raise state.error("setpbwparameters SOLVER", f":setpbwparameters SOLVER {solver}: does not solve the "
                                                         f"{exc.mode} form (expected one of {', '.join(exc.known)}) "
                                                         f"(HORIZON {horizon})") from None
        if not b.available():
            raise state.error("setpbwparameters SOLVER", f":setpbwparameters SOLVER {b.name}: the Python "
                                                         f"package {b.module!r} is not installed "
                                                         f"(pip install {b.module})")
    return PbwSettings(margins=(float(c["XY"][0]), float(c["XY"][1])), T=T, r=int(round(n)), N=N,
                       formulation=q["FORMULATION"][0], alpha=float(q["WEIGHTS"][0]), beta=float(q["WEIGHTS"][1]),
                       horizon=horizon, solver=solver, every_sample=q["SAMPLES"][0] == "control")


# -- the strategy -------------------------------------------------------------------------------

def integrate_jerk(T: float, r: int, x0: np.ndarray, jerks: np.ndarray) -> np.ndarray:
    """Exact states at every control sample of a jerk held over QP periods of r samples.

    Args:
        x0: (3, m) initial state; jerks: (M, m).

    Returns:
        (M·r, 3, m): row k is the state at (k+1)·T.
    """
    u = np.repeat(jerks, r, axis=0)
    a = x0[2] + T * np.cumsum(u, axis=0)
    a_prev = np.vstack((x0[2:3], a[:-1]))
    v = x0[1] + np.cumsum(T * a_prev + T * T / 2 * u, axis=0)
    v_prev = np.vstack((x0[1:2], v[:-1]))
    c = x0[0] + np.cumsum(T * v_prev + T * T / 2 * a_prev + T**3 / 6 * u, axis=0)
    return np.stack((c, v, a), axis=1)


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
        h = m.com_height / m.gravity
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
