"""Tidy CSV files from a trajectory file: one per group, one row per sample, one column per variable.

``DIR/<group>.csv`` (``/feet/left`` → ``feet_left.csv``): per-sample groups start
with a ``time [s]`` column; every header cell is ``name [unit]`` (``[-]`` for a
pure number). Values are written with Python's shortest round-trip repr, so they
read back bit for bit; a value that is not finite (NaN: a sample ``/simulation``
did not simulate; ±inf: no limit) is an empty cell (``null`` in a JSON list), never
the text ``nan`` or ``inf``. ``DIR/attributes.csv`` holds the attributes (object,
attribute, value). Layout in ``docs/export.md``.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from hwpg_cli.errors import BadInput
from hwpg_cli.io.atomic import atomic_outputs, write_bytes

#: attributes that are HDF5 plumbing, not content
_PLUMBING = {"DIMENSION_LIST", "REFERENCE_LIST", "CLASS", "NAME", "units", "frame"}
_VECTOR = {2: ("x", "y"), 3: ("x", "y", "z")}
_QUAT = ("qx", "qy", "qz", "qw")
_NOT_PER_SAMPLE = ("footsteps/", "joints/limits/")


def _json_number(x):  # noqa: ANN001, ANN202 - a numpy scalar's item
    return x if not isinstance(x, float) or math.isfinite(x) else None


def _unit(u: str) -> str:
    return f"[{u}]" if u else "[-]"


def _str(v) -> str:
    if isinstance(v, bytes):
        return v.decode("utf-8", errors="replace")
    if isinstance(v, np.ndarray):
        return json.dumps([_str(x) if isinstance(x, (bytes, str, np.str_)) else _json_number(x.item())
                           for x in v.ravel()])
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return ""  # as in the value cells: no NaN or inf text in an exported file
    return v if isinstance(v, str) else repr(v)


def _joint_columns(prefix: str, width: int, names: list[str], units: list[str], root: tuple[str, ...],
                   root_units: tuple[str, ...]) -> list[tuple[str, str]] | None:
    joints = names[1:]
    if len(joints) + len(root) != width:
        return None
    ju = units[-1] if units else ""
    return ([(f"{prefix}_root_joint_{c}", u) for c, u in zip(root, root_units)]
            + [(f"{prefix}_{j}", ju) for j in joints])


def columns(path: str, shape: tuple[int, ...], attrs, joint_names: list[str]) -> list[tuple[str, str]]:
    """``(column name, unit)`` of each column of a dataset (the sample axis is the rows)."""
    name = path.rsplit("/", 1)[-1]
    units = str(_str(attrs.get("units", "")))
    width = int(np.prod(shape[1:])) if len(shape) > 1 else 1
    if len(shape) == 1:
        return [(name, units)]
    parts = [u.strip() for u in units.split(",")]
    if path == "joints/q":
        cols = _joint_columns("q", width, joint_names, parts, ("x", "y", "z") + _QUAT,
                              (parts[0],) * 3 + ("",) * 4)
        if cols:
            return cols
    if path in ("joints/v", "joints/a"):
        lin, ang = (parts[0], parts[-1])
        cols = _joint_columns(name, width, joint_names, parts, ("x", "y", "z", "wx", "wy", "wz"),
                              (lin,) * 3 + (ang,) * 3)
        if cols:
            return cols
    if width == 4 and _str(attrs.get("quat_order", "")) == "xyzw":
        return [(f"{name}_{c}", "") for c in _QUAT]
    labels = attrs.get("columns")
    if labels is not None:
        labels = [x.strip() for x in _str(labels).split(",")]
        if len(labels) == width:
            return [(f"{name}_{c}", units) for c in labels]
    if len(shape) == 2 and width in _VECTOR:
        return [(f"{name}_{c}", units) for c in _VECTOR[width]]
    return [(f"{name}_{i}", units) for i in range(width)]


def _csv_text(header: list[str], cols: list) -> str:
    """CSV text of columns: numeric arrays (bools and ints as integers, floats as repr) or lists of str."""
    lists = []
    for c in cols:
        if isinstance(c, np.ndarray):
            c = c.astype(int) if c.dtype.kind == "b" else c
            # no value (NaN: not simulated after a fall; ±inf: no limit) is an empty cell
            lists.append([x if math.isfinite(x) else None for x in c.tolist()] if c.dtype.kind == "f" else c.tolist())
        else:
            lists.append(list(c))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(zip(*lists))
    return buf.getvalue()


def _add(header: list[str], cols: list, path: str, d, rows: int, joint_names: list[str]) -> None:
    v = np.asarray(d[()]).reshape(rows, -1)
    for j, (c, u) in enumerate(columns(path, d.shape, d.attrs, joint_names)[: v.shape[1]]):
        header.append(f"{c} {_unit(u)}")
        cols.append(v[:, j])


def csv_tables(f) -> dict[str, str]:
    """``{file name: CSV text}`` for every group of an open trajectory file holding datasets."""
    import h5py

    n = f["time"].shape[0]
    time = np.asarray(f["time"][()])
    joint_names = [_str(x) for x in f["joints"].attrs.get("joint_names", [])] if "joints" in f else []
    groups: dict[str, list[tuple[str, h5py.Dataset]]] = {}

    def visit(name: str, obj) -> None:
        if isinstance(obj, h5py.Dataset) and name != "time":
            groups.setdefault(name.rpartition("/")[0], []).append((name, obj))

    f.visititems(visit)
    out: dict[str, str] = {}
    for group, members in groups.items():
        base = group.replace("/", "_") or "root"
        per_sample = [(p, d) for p, d in members
                      if d.ndim >= 1 and d.shape[0] == n and not p.startswith(_NOT_PER_SAMPLE)]
        if per_sample:
            header: list[str] = ["time [s]"]
            cols: list[Any] = [time]
            for p, d in per_sample:
                _add(header, cols, p, d, n, joint_names)
            out[f"{base}.csv"] = _csv_text(header, cols)
        # other numeric datasets (footsteps, limits …), one file per row count
        taken = {p for p, _ in per_sample}
        by_rows: dict[int, list[tuple[str, h5py.Dataset]]] = {}
        for p, d in members:
            if p not in taken and d.ndim >= 1 and d.dtype.kind in "biuf":
                by_rows.setdefault(d.shape[0], []).append((p, d))
        for rows, items in sorted(by_rows.items()):
            header, cols = [], []
            if group == "joints/limits" and rows == len(joint_names) - 1:
                header, cols = ["joint [-]"], [joint_names[1:]]
            for p, d in items:
                _add(header, cols, p, d, rows, joint_names)
            name = f"{base}.csv" if not per_sample and len(by_rows) == 1 else f"{base}_{rows}_rows.csv"
            out[name] = _csv_text(header, cols)
    out["attributes.csv"] = _attributes(f)
    return out


def _attributes(f) -> str:
    import h5py

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["object", "attribute", "value"])

    def emit(name: str, obj) -> None:
        for k, v in obj.attrs.items():
            if isinstance(obj, h5py.Dataset) and k in _PLUMBING:
                continue  # units and frames are in the CSV headers
            w.writerow(["/" + name, k, _str(v)])

    emit("", f)
    f.visititems(emit)
    return buf.getvalue()


def export_csv(f, directory: str | Path) -> list[Path]:
    """Write the tidy CSV files of an open trajectory file into ``directory`` (created if needed).

    Raises:
        BadInput: ``directory`` is a file, or its parent folder does not exist.
    """
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise BadInput(f"{directory}: is a file (expected a folder for the CSV files)")
    tables = csv_tables(f)
    created = False
    if not directory.exists():
        parent = directory.parent if str(directory.parent) else Path(".")
        if not parent.is_dir():
            raise BadInput(f"{directory}: the folder {parent} does not exist")
        try:
            directory.mkdir()
        except OSError as exc:
            raise BadInput(f"{directory}: cannot create the folder ({exc.strerror or exc})") from None
        created = True
    paths = [directory / name for name in tables]
    try:
        with atomic_outputs(paths) as temps:
            for tmp, text in zip(temps, tables.values()):
                write_bytes(tmp, text.encode("utf-8"))
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                directory.rmdir()  # only if still empty
        raise
    return paths
