"""What a failed validation means for the command line: exit 3, and a message that says which check.

``hwpg plan`` writes the file of a plan that fails a check (so that ``hwpg plot``
and ``hwpg validate`` can show where it fails), then exits 3 with
:class:`~hwpg_cli.errors.ValidationFailed`; ``--lenient`` exits 0 instead,
``--strict`` writes no file. ``hwpg simulate`` reads the stored verdict
(:func:`stored_verdict`) and says in its report that a plan which stands in
simulation may still have failed validation.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from hwpg_cli.errors import ValidationFailed
from hwpg_cli.io.reading import text
from hwpg_cli.validation.report import ValidationReport


@contextmanager
def summary_before_failure(quiet: bool, echo: Callable[[str], Any]) -> Iterator[None]:
    """Around planning one file: on :class:`ValidationFailed`, print the usual summary (unless ``quiet``), re-raise."""
    try:
        yield
    except ValidationFailed as exc:  # written, but invalid: the summary, then the error (exit 3)
        if not quiet:
            echo(exc.summary)
        raise


def failure_message(path: Path | str, report: ValidationReport) -> str:
    """One line: which checks failed, what each measured, and that the file is there to look at."""
    names = ", ".join(c.name for c in report.failed)
    what = " | ".join(f"{c.name}: {c.message}" for c in report.failed)
    return (f"{path}: the plan fails validation ({names}): {what}; the file is written for inspection "
            f"(hwpg plot, hwpg validate); --lenient exits 0, --strict writes no file")


def stored_verdict(f: Any) -> tuple[bool, str] | None:
    """(passed, the failed checks' names) of the ``/validation`` group of the open h5py file ``f``, or None."""
    if "validation" not in f:
        return None
    attrs = f["validation"].attrs
    return bool(attrs.get("passed", True)), text(attrs.get("failed", ""))


def simulation_note(path: Path) -> str:
    """The report row on validation for ``hwpg simulate``: what the stored verdict says, or ''."""
    import h5py

    with h5py.File(path, "r") as f:
        v = stored_verdict(f)
    if v is None:
        return "not validated (hwpg validate checks the plan)"
    if v[0]:
        return "PASS (every check of hwpg validate)"
    return (f"FAIL ({v[1]}): the plan fails validation; standing in this simulation does not make it "
            "valid (hwpg validate; hwpg plot shows where)")
