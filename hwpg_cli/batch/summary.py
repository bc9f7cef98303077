"""The end of a batch: its exit code, the table on stdout, the ``--summary`` file."""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Callable
from dataclasses import asdict

from hwpg_cli.batch.jobs import JobResult
from hwpg_cli.errors import EXIT_BAD_INPUT, EXIT_OK, EXIT_REJECTED, EXIT_RUNTIME


def batch_exit_code(results: list[JobResult], planned: int) -> int:
    """0 only if every job ran and succeeded; else 1 for any unexpected error, 2 for bad input, 3 rejected."""
    codes = {r.exit_code for r in results}
    if codes <= {EXIT_OK} and len(results) == planned:
        return EXIT_OK
    for code in (EXIT_RUNTIME, EXIT_BAD_INPUT, EXIT_REJECTED):
        if code in codes:
            return code
    return EXIT_RUNTIME  # stopped early (fail-fast) without a failure code: should not happen


def _validation(r: JobResult) -> str:
    # "FAIL: 1 of 8 checks failed (zmp_support)" -> "FAIL (zmp_support)"; the full line is in --summary
    head, _, rest = r.validation.partition(":")
    names = rest[rest.find("("):] if "(" in rest else ""
    return f"{head} {names}".strip() or "-"


#: table column → (cell of a result, shown only when some result has it)
COLUMNS: dict[str, tuple[Callable[[JobResult], str], Callable[[JobResult], bool] | None]] = {
    "script": (lambda r: os.path.basename(r.script), None),
    "robot": (lambda r: r.robot or "-", lambda r: bool(r.robot)),
    "values": (lambda r: r.label or "-", None),
    "exit": (lambda r: str(r.exit_code), None),
    "verdict": (lambda r: r.verdict, None),
    "validation": (_validation, lambda r: bool(r.validation)),
    "simulation": (lambda r: r.simulation or "-", lambda r: bool(r.simulation)),
    "time [s]": (lambda r: f"{r.duration:.2f}", None),
    "samples": (lambda r: str(r.samples), None),
}


def summary_table(results: list[JobResult]) -> str:
    """One row per job, aligned; the validation and simulation columns only when a job has them."""
    shown = [name for name, (_, wanted) in COLUMNS.items() if wanted is None or any(map(wanted, results))]
    rows = [tuple(shown)] + [tuple(COLUMNS[name][0](r) for name in shown) for r in results]
    widths = [max(len(row[i]) for row in rows) for i in range(len(shown))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in rows)


SUMMARY_FIELDS = ("script", "robot", "output", "label", "exit_code", "verdict", "duration", "samples", "validation",
                  "simulation", "worker", "message")


def summary_text(results: list[JobResult], fmt: str) -> str:
    """The machine-readable summary (``json`` or ``csv``): one record per job, one line per record."""
    records = [{k: asdict(r)[k] for k in SUMMARY_FIELDS} for r in results]
    if fmt == "json":
        return json.dumps(records, indent=2) + "\n"
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=SUMMARY_FIELDS, lineterminator="\n")
    w.writeheader()
    w.writerows(records)
    return buf.getvalue()
