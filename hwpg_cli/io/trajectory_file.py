"""Reading and writing the HDF5 trajectory file (layout in ``docs/hdf5.md``)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hwpg_cli.errors import TrajectoryFileError
from hwpg_cli.io.attributes import set_attributes
from hwpg_cli.io.chunk_store import create_dataset, storage_options
from hwpg_cli.io.columns import column_names

__all__ = ["Dataset", "open_trajectory", "storage_options", "write_trajectory"]

FORMAT = "hwpg-trajectory"
FORMAT_VERSION = 1

#: datasets every trajectory file has, whatever the robot
REQUIRED = (
    "time",
    "com/position",
    "com/velocity",
    "com/acceleration",
    "zmp/reference",
    "feet/left/position",
    "feet/right/position",
    "feet/left/contact",
    "feet/right/contact",
    "footsteps/position",
)
#: datasets a multibody plan has in addition
REQUIRED_MULTIBODY = ("joints/q", "joints/v", "joints/a", "zmp/multibody")

class Dataset:
    """A dataset to write: values plus the attributes the layout requires."""

    __slots__ = ("values", "units", "frame", "attrs")

    def __init__(self, values: Any, units: str, frame: str = "", **attrs: Any):
        self.values = np.asarray(values)
        self.units, self.frame, self.attrs = units, frame, attrs


def write_trajectory(path: Path, root_attrs: Mapping[str, Any], datasets: Mapping[str, Dataset],
                     group_attrs: Mapping[str, Mapping[str, Any]] | None = None) -> None:
    """Write a complete trajectory file at ``path`` (call it inside ``atomic_output``).

    Args:
        path: file to create (overwritten).
        root_attrs: root attributes; ``format`` and ``format_version`` are added.
        datasets: ``"group/name" → Dataset``; ``time`` must be among them. Every
            dataset whose first axis has the length of ``time`` gets it as its
            dimension scale.
        group_attrs: ``"group" → {attribute: value}`` for groups (created if needed).
    """
    from h5py import h5ds

    from hwpg_cli.io.h5image import hdf5_in_memory

    time = datasets["time"].values
    n = time.shape[0]
    with hdf5_in_memory(path, track_order=True) as f:
        set_attributes(f["/"].id, {"format": FORMAT, "format_version": FORMAT_VERSION, **root_attrs})
        scale = create_dataset(f, "time", time)
        set_attributes(scale, {"units": "s", "frame": ""})
        h5ds.set_scale(scale, b"time")
        groups = {"": f}
        for name, ds in datasets.items():
            if name == "time":
                continue
            values = ds.values
            group, _, leaf = name.rpartition("/")
            if group not in groups:
                groups[group] = f.require_group(group)
            h = create_dataset(groups[group], leaf, values)
            attrs = {"units": ds.units, "frame": ds.frame, **ds.attrs}
            columns = column_names(name, values.shape)
            if columns and "columns" not in ds.attrs:
                attrs["columns"] = ",".join(columns)
            set_attributes(h, attrs)
            if values.ndim >= 1 and values.shape[0] == n:
                h5ds.attach_scale(h, scale, 0)
        for group, extra in (group_attrs or {}).items():
            set_attributes(f.require_group(group).id, extra)


def open_trajectory(path: str | Path, mode: str = "r"):
    """Open an hwpg trajectory file after checking that it is one.

    Raises:
        TrajectoryFileError: (exit code 2) the path is missing, not HDF5, truncated,
            not an hwpg trajectory, of a newer ``format_version``, or lacks a
            required dataset. The message is one line naming the file.
    """
    import h5py

    path = Path(path)
    if not path.exists():
        raise TrajectoryFileError(f"{path}: no such file")
    if path.is_dir():
        raise TrajectoryFileError(f"{path}: is a directory (expected an hwpg HDF5 trajectory file)")
    if not path.is_file():  # a FIFO or a device would block or never end
        raise TrajectoryFileError(f"{path}: is not a regular file (expected an hwpg HDF5 trajectory file)")
    try:
        is_hdf5 = h5py.is_hdf5(path)
    except OSError as exc:
        raise TrajectoryFileError(f"{path}: cannot read ({exc})") from exc
    if not is_hdf5:
        raise TrajectoryFileError(f"{path}: not an HDF5 file (expected an hwpg trajectory written by 'hwpg plan')")
    try:
        f = h5py.File(path, mode)
    except OSError as exc:
        raise TrajectoryFileError(f"{path}: corrupt or truncated HDF5 file ({_short(exc)})") from exc
    try:
        check_trajectory(f, path)
    except BaseException:
        f.close()
        raise
    return f


def check_trajectory(f, path: Path) -> None:
    """Validate the format attributes and the required datasets of an open file."""
    fmt = f.attrs.get("format")
    if isinstance(fmt, bytes):
        fmt = fmt.decode(errors="replace")
    if fmt != FORMAT:
        raise TrajectoryFileError(f"{path}: not an hwpg trajectory (attribute format={fmt!r}, expected {FORMAT!r})")
    version = f.attrs.get("format_version")
    try:
        version = int(version)
    except (TypeError, ValueError):
        raise TrajectoryFileError(f"{path}: format_version={version!r} is not an integer") from None
    if version > FORMAT_VERSION:
        raise TrajectoryFileError(
            f"{path}: format_version {version} is newer than this hwpg reads ({FORMAT_VERSION}); upgrade hwpg"
        )
    if version < 1:
        raise TrajectoryFileError(f"{path}: invalid format_version {version}")
    import h5py

    from hwpg_cli.io.trajectory_checks import check_contents

    required = REQUIRED + (REQUIRED_MULTIBODY if bool(f.attrs.get("multibody", False)) else ())
    try:
        for name in required:
            if name not in f:
                raise TrajectoryFileError(f"{path}: missing dataset /{name}")
            if not isinstance(f[name], h5py.Dataset):
                raise TrajectoryFileError(f"{path}: /{name} is a group (expected a dataset)")
        check_contents(f, path)
    except (OSError, KeyError, RuntimeError, ValueError, TypeError) as exc:
        raise TrajectoryFileError(f"{path}: corrupt HDF5 file ({_short(exc)})") from exc


def _short(exc: BaseException) -> str:
    return str(exc).splitlines()[0][:160] if str(exc) else type(exc).__name__
