"""The walk's parameters, checked together once the script and ``--set`` are read.

Each command registers its own value; this module turns the values that the
core pipeline reads into one frozen dataclass and checks what relates several
of them (a preview time that is a multiple of the period, …), naming the line
that set the offending value.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from typing import Any

from hwpg_cli.language.parser import ScriptState


@dataclass(frozen=True)
class WalkParameters:
    """Parameters of the core pipeline.

    Attributes:
        period: control (sampling) period T [s].
        preview_time: preview window of the preview controllers [s].
        com_height: z_c of the cart-table model [m]; None: the reference pose's CoM height.
        omega: toe/heel pitch at lift-off and landing [deg].
        step_height: swing apex height [m].
        tss: single-support time [s]; tds: double-support time [s].
        arm_gain: ``:armparameters`` gain (0: no arm swing).
        walkmode: ``:walkmode``.
        algorithm: ``:SetAlgoForZmpTrajectory``.
        zmp_frame: ``:SetZMPFrame`` (``world`` or ``waist``).
    """

    period: float
    preview_time: float
    com_height: float | None
    omega: float
    step_height: float
    tss: float
    tds: float
    arm_gain: float
    walkmode: int
    algorithm: str
    zmp_frame: str

    @property
    def preview_samples(self) -> int:
        return int(round(self.preview_time / self.period))


def _is_multiple(value: float, period: float) -> bool:
    n = value / period
    return abs(n - round(n)) < 1e-6 and round(n) >= 1


def walk_parameters(state: ScriptState) -> WalkParameters:
    """Build and cross-check the core parameters from a script state."""
    v = state.values
    comh = v.get("comheight")
    p = WalkParameters(
        period=v["samplingperiod"], preview_time=v["previewcontroltime"],
        com_height=None if comh is None or comh == 0.0 else comh, omega=v["omega"], step_height=v["stepheight"],
        tss=v["singlesupporttime"], tds=v["doublesupporttime"], arm_gain=v["armparameters"],
        walkmode=v.get("walkmode", 0), algorithm=v["SetAlgoForZmpTrajectory"], zmp_frame=v["SetZMPFrame"])
    T = p.period
    for name, value in (("previewcontroltime", p.preview_time), ("singlesupporttime", p.tss),
                        ("doublesupporttime", p.tds)):
        if not _is_multiple(value, T):
            raise state.error(name, f":{name} {value:g} is not a multiple of the sampling period {T:g} s "
                                    f"(expected a whole number of control periods)", because_of="samplingperiod")
    if p.preview_time / T > 20000:
        raise state.error("previewcontroltime", f":previewcontroltime {p.preview_time:g} is "
                                                f"{p.preview_time / T:.0f} samples (expected at most 20000)")
    for st in state.steps:
        if st.kind == "stepseq" and st.walkmode == 5:
            for i in range(0, len(st.values), 5):
                for j, name in ((3, "tss"), (4, "tds")):
                    value = st.values[i + j]
                    if not _is_multiple(value, T):
                        at = st.arg_locs[i + j] if st.arg_locs else st.loc
                        raise at.error(f":stepseq step {i // 5}: {name} {value:g} is not a multiple of the "
                                       f"sampling period {T:g} s (expected a whole number of periods)")
    if p.tss <= 2 * T:
        raise state.error("singlesupporttime", f":singlesupporttime {p.tss:g} is too short for the period "
                                               f"{T:g} s (expected at least 3 periods)", because_of="samplingperiod")
    return p


def parameters_json(state: ScriptState) -> str:
    """Every parameter value actually used, as JSON (stored in the trajectory file)."""
    def plain(x: Any) -> Any:
        if isinstance(x, tuple):
            return [plain(e) for e in x]
        if isinstance(x, float) and not math.isfinite(x):
            return str(x)
        return x
    return json.dumps({k: plain(v) for k, v in sorted(state.values.items())}, sort_keys=True)


def as_dict(p: WalkParameters) -> dict[str, Any]:
    return asdict(p)
