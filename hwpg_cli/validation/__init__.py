"""Validation of a plan: ZMP support, joint limits, feet, reach, self-collision of the legs.

A library for ``hwpg plan`` (on the data it has in memory) and ``hwpg validate``
(on a file)::

    from hwpg_cli.validation import inputs_from_datasets, run_checks

    data, attrs = inputs_from_datasets(datasets, root_attrs, group_attrs)
    report = run_checks(data, attrs, robot=robot)
    print("\\n".join(report.summary_lines()))
    datasets.update(report.datasets())          # /validation/<check> series
    group_attrs.update(report.group_attrs())    # /validation attributes

The checks, their thresholds and the ``/validation`` layout: ``docs/validate.md``
and ``docs/hdf5.md``.
"""

from hwpg_cli.validation.base import CHECKS, Check, check_names, register_check
from hwpg_cli.validation.context import (
    CheckContext,
    ModelUnavailable,
    Thresholds,
    flatten_attrs,
    inputs_from_datasets,
    inputs_from_file,
)
from hwpg_cli.validation.report import CheckResult, ValidationReport
from hwpg_cli.validation.runner import ORDER, run_checks
from hwpg_cli.validation.storage import store_report, validate_file, write_validation

__all__ = [
    "CHECKS", "Check", "CheckContext", "CheckResult", "ModelUnavailable", "ORDER", "Thresholds",
    "ValidationReport", "check_names", "flatten_attrs", "inputs_from_datasets", "inputs_from_file",
    "register_check", "run_checks", "store_report", "validate_file", "write_validation",
]
