"""Results of the validation checks and the ``/validation`` group they are stored as.

One :class:`CheckResult` per check (frozen, with its per-sample series), collected
in a :class:`ValidationReport`. The report knows how to print itself
(:meth:`ValidationReport.summary_lines`) and how to become HDF5 datasets and
group attributes (:meth:`ValidationReport.datasets`,
:meth:`ValidationReport.group_attrs`; layout in ``docs/hdf5.md``, section
``/validation``).
"""

from __future__ import annotations

import json
import math
import operator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hwpg_cli.io.trajectory_file import Dataset

PASS, FAIL, SKIP = "pass", "fail", "skip"
GROUP = "validation"

_COMPARE = {">=": operator.ge, "<=": operator.le, ">": operator.gt, "<": operator.lt}


def compare(value: float, comparison: str, threshold: float) -> bool:
    """``value <comparison> threshold``; NaN never passes."""
    return not math.isnan(value) and bool(_COMPARE[comparison](value, threshold))


@dataclass(frozen=True, eq=False)  # eq=False: numpy fields
class CheckResult:
    """The outcome of one check.

    Attributes:
        name: identifier (``zmp_support``, ``joint_limits`` …), also the dataset name.
        title: what is checked, in a few words.
        status: ``"pass"``, ``"fail"`` or ``"skip"`` (not applicable to this file).
        value: the worst value of the checked quantity, in ``units`` (NaN when skipped).
        units: units of ``value``, ``threshold`` and ``series`` (``"m"``, ``"rad"``, ``""`` …).
        comparison: the check passes when ``value <comparison> threshold`` (``>=``, ``<=``, ``>``).
        threshold: the limit ``value`` is compared with, in ``units``.
        time: time of the worst value [s] (NaN if there is none).
        message: one line for the terminal: the worst value, where, and what it means.
        series: (N,) or (N, k) per-sample values of the quantity (None if skipped).
        columns: names of the series' columns when it has several (``("left", "right")``).
        quantity: what one series value is, for the file's readers.
        exact: (N,) bool where ``series`` is the quantity itself, False where it is only a bound
            of it (stored as ``<name>_exact``); None: exact at every sample.
        seconds: wall-clock cost of the check [s] (printed, never stored in the file).
    """

    name: str
    title: str
    status: str
    value: float = math.nan
    units: str = ""
    comparison: str = ">="
    threshold: float = math.nan
    time: float = math.nan
    message: str = ""
    series: np.ndarray | None = None
    columns: tuple[str, ...] = ()
    quantity: str = ""
    exact: np.ndarray | None = None
    seconds: float = field(default=0.0, compare=False)

    @property
    def passed(self) -> bool:
        """True unless the check failed (a skipped check does not fail the plan)."""
        return self.status != FAIL

    @classmethod
    def skipped(cls, name: str, title: str, reason: str) -> CheckResult:
        return cls(name=name, title=title, status=SKIP, message=reason)

    @classmethod
    def measured(cls, name: str, title: str, *, value: float, units: str, comparison: str, threshold: float,
                 time: float, message: str, series: np.ndarray | None = None, columns: tuple[str, ...] = (),
                 quantity: str = "", extra_failure: bool = False, exact: np.ndarray | None = None) -> CheckResult:
        """A result whose status follows from ``value <comparison> threshold`` (and ``extra_failure``)."""
        ok = compare(float(value), comparison, float(threshold)) and not extra_failure
        return cls(name=name, title=title, status=PASS if ok else FAIL, value=float(value), units=units,
                   comparison=comparison, threshold=float(threshold), time=float(time), message=message,
                   series=series, columns=columns, quantity=quantity, exact=exact)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no series, no timing)."""
        return {"name": self.name, "title": self.title, "status": self.status, "value": _json_float(self.value),
                "units": self.units, "comparison": self.comparison, "threshold": _json_float(self.threshold),
                "time": _json_float(self.time), "message": self.message}


@dataclass(frozen=True, eq=False)
class ValidationReport:
    """All check results of one plan.

    Attributes:
        checks: the results, in the order they ran.
        zmp_source: the dataset the ZMP check used (``zmp/multibody`` or ``zmp/reference``).
        seconds: total wall-clock cost [s] (printed, never stored).
        shared_costs: costs shared by several checks [s]: loading the model and the
            collision meshes, the forward kinematics (not included in the checks' own).
    """

    checks: tuple[CheckResult, ...]
    zmp_source: str = ""
    seconds: float = 0.0
    shared_costs: dict[str, float] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """True if no check failed."""
        return all(c.passed for c in self.checks)

    @property
    def failed(self) -> tuple[CheckResult, ...]:
        return tuple(c for c in self.checks if c.status == FAIL)

    def __getitem__(self, name: str) -> CheckResult:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(f"no check {name!r} (checks: {', '.join(c.name for c in self.checks)})")

    def verdict_line(self) -> str:
        n = len(self.checks)
        skipped = sum(c.status == SKIP for c in self.checks)
        failed = self.failed
        tail = f", {skipped} skipped" if skipped else ""
        if failed:
            return (f"validation: FAIL: {len(failed)} of {n} checks failed "
                    f"({', '.join(c.name for c in failed)}){tail}")
        return f"validation: PASS: {n - skipped} of {n} checks passed{tail}"

    def summary_lines(self, timings: bool = False) -> list[str]:
        """The verdict, then one line per check (``timings``: append each check's cost)."""
        width = max((len(c.name) for c in self.checks), default=0)
        lines = [self.verdict_line()]
        for c in self.checks:
            cost = f" [{c.seconds * 1e3:.0f} ms]" if timings else ""
            lines.append(f"  {c.status.upper():4}  {c.name:<{width}}  {c.message}{cost}")
        if timings:
            shared = ", ".join(f"{k} {v * 1e3:.0f} ms" for k, v in self.shared_costs.items())
            lines.append(f"  validation took {self.seconds:.2f} s" + (f" (of which {shared})" if shared else ""))
        return lines

    def datasets(self, group: str = GROUP) -> dict[str, Dataset]:
        """``{"validation/<check>": Dataset}`` for every check that produced a series (and
        ``validation/<check>_exact`` for a series that is a bound at some samples).

        Each dataset carries the check's verdict as attributes (``status``, ``passed``,
        ``value``, ``threshold``, ``comparison``, ``time``, ``message``, ``title``,
        ``quantity`` and, for several columns, ``columns``).
        """
        out: dict[str, Dataset] = {}
        for c in self.checks:
            if c.series is None:
                continue
            attrs: dict[str, Any] = {"title": c.title, "quantity": c.quantity, "status": c.status,
                                     "passed": c.passed, "value": float(c.value), "threshold": float(c.threshold),
                                     "comparison": c.comparison, "time": float(c.time), "message": c.message}
            if c.columns:
                attrs["columns"] = ",".join(c.columns)
            out[f"{group}/{c.name}"] = Dataset(np.asarray(c.series, dtype=float), c.units, "", **attrs)
            if c.exact is not None:
                out[f"{group}/{c.name}_exact"] = Dataset(np.asarray(c.exact, dtype=bool), "", "", quantity=(
                    f"True where /{group}/{c.name} is the {c.quantity.split(' (')[0]} itself, False where it "
                    "is a lower bound of it"))
        return out

    def group_attrs(self, group: str = GROUP) -> dict[str, dict[str, Any]]:
        """``{"validation": {attribute: value}}``: the verdict and every check (skipped ones too)."""
        return {group: {
            "passed": self.passed,
            "verdict": self.verdict_line(),
            "summary": "\n".join(self.summary_lines()),
            "n_checks": len(self.checks),
            "n_failed": len(self.failed),
            "failed": ",".join(c.name for c in self.failed),
            "zmp_source": self.zmp_source,
            "checks": json.dumps([c.as_dict() for c in self.checks]),
        }}


def _json_float(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None
