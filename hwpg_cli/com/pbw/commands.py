"""The PBW commands, ``:setpbwconstraint`` and ``:setpbwparameters``, and the settings read from them.

- ``:setpbwconstraint XY mx my | T t | N n`` (jrl-walkgen's): total margins on the
  sole, the QP period (the jerk is held constant over it), the horizon in QP periods.
- ``:setpbwparameters FORMULATION eq18|eq19|eq20 | WEIGHTS α β | HORIZON receding|whole
  | SOLVER name | SAMPLES control|qp`` (hwpg's): see ``docs/pbw.md``.

Each keyword's values are converted by the registry's own :meth:`Arg.convert` (the ranges are
those ``hwpg commands`` shows), so every error is one line at the word that is wrong.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hwpg_cli.language.registry import REGISTRY, Arg, CommandSpec
from hwpg_cli.language.tokens import Location, Token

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
#: the longest horizon [QP periods]: its dense matrices are N·r × N
MAX_N = 2000

Keys = dict[str, tuple[Arg, ...]]


def _solvers() -> list[str]:
    from hwpg_cli.com.pbw.backends import backend_names

    return ["auto", *backend_names()]


CONSTRAINT_KEYS: Keys = {
    "XY": (Arg("XY", float, "m", minimum=0.0), Arg("XY", float, "m", minimum=0.0)),
    "T": (Arg("T", float, "s", positive=True),),
    "N": (Arg("N", int, minimum=1, maximum=MAX_N),),
}
PARAMETER_KEYS: Keys = {
    "FORMULATION": (Arg("FORMULATION", str, choices=FORMULATIONS),),
    "WEIGHTS": (Arg("WEIGHTS", float, minimum=0.0), Arg("WEIGHTS", float, minimum=0.0)),
    "HORIZON": (Arg("HORIZON", str, choices=HORIZONS),),
    "SOLVER": (Arg("SOLVER", str, choices=_solvers),),
    "SAMPLES": (Arg("SAMPLES", str, choices=SAMPLINGS),),
}


def _flat_to_dict(flat: tuple, keys: Keys) -> dict[str, tuple]:
    out, i = {}, 0
    while i < len(flat):
        k = flat[i]
        n = len(keys[k])
        out[k] = tuple(flat[i + 1:i + 1 + n])
        i += 1 + n
    return out


def _dict_to_flat(d: dict[str, tuple], keys: Keys) -> tuple:
    out: list = []
    for k in keys:
        if k in d:
            out.append(k)
            out.extend(d[k])
    return tuple(out)


def _keyword_apply(cmd: str, keys: Keys) -> Callable[[Any, tuple, Location], None]:
    """``apply`` of a keyword command: ``KEY values… [KEY values…]``, each error at its token."""
    def apply(state: Any, values: tuple, loc: Location) -> None:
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
            schema = keys[key]
            n = len(schema)
            args = words[i + 1:i + 1 + n]
            got = next((j for j, a in enumerate(args) if a.upper() in keys), len(args))
            if got < n:
                raise at(i).error(f":{cmd} {key} takes {n} value{'s' if n > 1 else ''}, got {got}")
            # words are case-insensitive: converted lower-case
            current[key] = tuple(a.convert(Token(t.lower() if a.kind is str else t, at(i + 1 + j)), cmd)
                                 for j, (a, t) in enumerate(zip(schema, args)))
            state.origin[f"{cmd} {key}"] = at(i + 1)
            i += 1 + n
        state.set(cmd, _dict_to_flat(current, keys), loc)
    return apply


_C_DEFAULT = ("XY", *DEFAULT_MARGINS, "T", DEFAULT_T, "N", DEFAULT_N)
_P_DEFAULT = ("FORMULATION", "eq20", "WEIGHTS", DEFAULT_ALPHA, DEFAULT_BETA, "HORIZON", "whole",
              "SOLVER", "auto", "SAMPLES", "control")

REGISTRY.register(CommandSpec(
    name="setpbwconstraint", args=(Arg("XY mx my | T t | N n", str),), repeat=True, default=_C_DEFAULT,
    apply=_keyword_apply("setpbwconstraint", CONSTRAINT_KEYS),
    help="PBW QP (jrl-walkgen's): XY total margins on the sole [m] (0.07: 3.5 cm at the front and at the "
         "back), T period of the QP, over which the jerk is constant [s] (a multiple of :samplingperiod), N horizon "
         f"in QP periods (1 to {MAX_N})"), NAME)
REGISTRY.register(CommandSpec(
    name="setpbwparameters", args=(Arg("FORMULATION f | WEIGHTS alpha beta | HORIZON h | SOLVER s | SAMPLES w", str),),
    repeat=True, default=_P_DEFAULT, apply=_keyword_apply("setpbwparameters", PARAMETER_KEYS),
    help="PBW QP (hwpg's): FORMULATION eq18|eq19|eq20 (paper's eqs.), WEIGHTS alpha (CoM velocity) beta "
         "(distance to the heuristic ZMP) of eq. 20 relative to the jerk, HORIZON receding|whole, "
         "SOLVER auto|daqp|banded|piqp|…, SAMPLES control|qp (where the ZMP is constrained); docs/pbw.md"), NAME)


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


def read_settings(state: Any, period: float) -> PbwSettings:
    """Read and cross-check the PBW commands; errors are located at the command that set the value."""
    c = _flat_to_dict(state.values["setpbwconstraint"], CONSTRAINT_KEYS)
    q = _flat_to_dict(state.values["setpbwparameters"], PARAMETER_KEYS)
    T = float(c["T"][0])
    n = T / period
    if abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise state.error("setpbwconstraint T", f":setpbwconstraint T {T:g} is not a multiple of the sampling "
                                                f"period {period:g} s (expected a whole number of control periods, "
                                                f"e.g. {max(1, round(n)) * period:g})")
    horizon, solver = q["HORIZON"][0], q["SOLVER"][0]
    if not (q["FORMULATION"][0] == "eq18" and horizon == "receding"):
        _check_solver(state, horizon, solver)
    return PbwSettings(margins=(float(c["XY"][0]), float(c["XY"][1])), T=T, r=int(round(n)), N=int(c["N"][0]),
                       formulation=q["FORMULATION"][0], alpha=float(q["WEIGHTS"][0]), beta=float(q["WEIGHTS"][1]),
                       horizon=horizon, solver=solver, every_sample=q["SAMPLES"][0] == "control")


def _check_solver(state: Any, horizon: str, solver: str) -> None:
    """The solver solves that horizon's form and its Python package is installed (else a located error)."""
    from hwpg_cli.com.pbw.backends import UnknownSolver, get_backend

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
