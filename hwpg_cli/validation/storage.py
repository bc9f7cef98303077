"""The ``/validation`` group in a trajectory file: validate a file, replace the group atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hwpg_cli.io.columns import column_names
from hwpg_cli.io.trajectory_file import storage_options
from hwpg_cli.validation.context import Thresholds, inputs_from_file
from hwpg_cli.validation.report import GROUP, ValidationReport
from hwpg_cli.validation.runner import run_checks


def write_validation(f, report: ValidationReport) -> None:
    """Write ``report`` as the ``/validation`` group of an h5py file open for writing.

    An existing group is replaced: its datasets are overwritten in place when their
    shape is unchanged (re-validating a file does not make it grow), the others are
    deleted or created. Per-sample datasets get ``/time`` as their dimension scale,
    as every dataset of the file.
    """
    import h5py

    g = f.require_group(GROUP)
    _set_attrs(g, report.group_attrs()[GROUP])
    time = f.get("time")
    n = time.shape[0] if time is not None else -1
    new = report.datasets()
    for name in list(g.keys()):
        if f"{GROUP}/{name}" not in new:
            del g[name]
    for path, ds in new.items():
        values = ds.values
        attrs = {"units": ds.units, "frame": ds.frame, **ds.attrs}
        columns = column_names(path, values.shape)
        if columns:
            attrs.setdefault("columns", ",".join(columns))
        old = f.get(path)
        if isinstance(old, h5py.Dataset) and old.shape == values.shape and old.dtype == values.dtype:
            h = old
            if not np.array_equal(h[()], values, equal_nan=True):
                h[...] = values
        else:
            if path in f:
                del f[path]
            h = f.create_dataset(path, data=values, **storage_options(values))
            if time is not None and values.ndim >= 1 and values.shape[0] == n:
                h.dims[0].attach_scale(time)
        _set_attrs(h, attrs, keep=("DIMENSION_LIST",))


def _set_attrs(obj, attrs: dict, keep: tuple[str, ...] = ()) -> None:
    for k in list(obj.attrs.keys()):
        if k not in attrs and k not in keep:
            del obj.attrs[k]
    for k, v in attrs.items():
        if k in obj.attrs and _same(obj.attrs[k], v):
            continue  # rewriting an attribute allocates a new header block: the file would grow
        obj.attrs[k] = v


def _same(old, new) -> bool:
    a, b = np.asarray(old), np.asarray(new)
    if a.shape != b.shape:
        return False
    if a.dtype.kind in "OSU" or b.dtype.kind in "OSU":
        return [str(x) for x in a.ravel()] == [str(x) for x in b.ravel()] and a.dtype.kind == b.dtype.kind
    return a.dtype == b.dtype and bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))


def validate_file(path: str | Path, *, write: bool = True, thresholds: Thresholds | None = None,
                  robot=None) -> ValidationReport:
    """Run the checks on a trajectory file and (``write``) store the report in its ``/validation``.

    Raises:
        TrajectoryFileError: (exit 2) not a readable hwpg trajectory.
        HwpgError: the file cannot be rewritten (see :func:`store_report`).
    """
    from hwpg_cli.io.trajectory_file import open_trajectory

    path = Path(path)
    with open_trajectory(path) as f:
        data, attrs = _read(f, path)
    report = run_checks(data, attrs, robot, thresholds=thresholds)
    if write:
        store_report(path, report)
    return report


def store_report(path: str | Path, report: ValidationReport) -> None:
    """Replace the ``/validation`` group of the file ``path`` with ``report``, atomically.

    The file is copied to a temporary file in its folder, the group is written there,
    and the copy is renamed onto the file: a failure leaves the file as it was.
    """
    from hwpg_cli.io.atomic import atomic_output
    from hwpg_cli.io.h5image import hdf5_in_memory

    path = Path(path)
    with atomic_output(path) as tmp, hdf5_in_memory(tmp, source=path) as f:
        write_validation(f, report)


def _read(f, path: Path) -> tuple[dict, dict]:
    """The checks' inputs of an open file, with the checks a reader owes its user."""
    from hwpg_cli.errors import TrajectoryFileError

    try:
        data, attrs = inputs_from_file(f)
    except (OSError, KeyError, RuntimeError, ValueError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise TrajectoryFileError(f"{path}: corrupt HDF5 file ({first})") from exc
    n = data["time"].shape[0]
    for k, v in data.items():
        per_sample = not k.startswith(("footsteps/", "joints/limits/")) and not k.endswith("/toe_joint")
        if per_sample and (v.ndim == 0 or v.shape[0] != n):
            raise TrajectoryFileError(f"{path}: /{k} has {v.shape[0] if v.ndim else 0} rows, /time has {n}")
        if v.dtype.kind == "f" and not np.all(np.isfinite(v)) and not k.startswith("joints/limits/"):
            raise TrajectoryFileError(f"{path}: /{k} holds NaN or infinite values")
    if n == 0:
        raise TrajectoryFileError(f"{path}: /time is empty")
    for side in ("left", "right"):
        toe = data.get(f"feet/{side}/toe_joint")
        if toe is not None and toe.shape != (4,):
            raise TrajectoryFileError(f"{path}: /feet/{side}/toe_joint has shape {toe.shape} (expected (4,): "
                                      "the toe joint's x, the toe's length, its spring and damper)")
    if "footsteps/sole_xmin" not in attrs:
        raise TrajectoryFileError(f"{path}: /footsteps has no sole rectangle attributes (sole_xmin …)")
    return data, attrs
