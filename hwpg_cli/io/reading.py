"""Reading a trajectory file's datasets with their shapes checked: shared by ``hwpg plot`` and ``hwpg view``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from hwpg_cli.errors import HwpgError, TrajectoryFileError
from hwpg_cli.io.trajectory_file import open_trajectory

T = TypeVar("T")


def text(v: Any) -> str:
    """An HDF5 string attribute (bytes or str) as str."""
    return v.decode("utf-8", errors="replace") if isinstance(v, bytes) else str(v)


def read(f: Any, name: str, n: int | None, width: int | None = None, dtype: Any = float) -> np.ndarray:
    """``f[name]`` as an array of ``n`` rows (None: any) and ``width`` columns (None: any), or a one-line error."""
    arr = np.asarray(f[name][()], dtype=dtype)
    if n is not None and (arr.ndim == 0 or arr.shape[0] != n):
        raise TrajectoryFileError(f"/{name} has {arr.shape[0] if arr.ndim else 0} rows, /time has {n}")
    if width is not None and (arr.ndim != 2 or arr.shape[1] != width):
        raise TrajectoryFileError(f"/{name} has shape {arr.shape}, expected (rows, {width})")
    return arr


def optional(f: Any, name: str, n: int | None, width: int | None = None, dtype: Any = float) -> np.ndarray | None:
    """:func:`read`, or None when the file has no ``name``."""
    return read(f, name, n, width, dtype) if name in f else None


def obstacle_corners(f: Any) -> np.ndarray | None:
    """(K, 8, 3) corners [m] of the obstacles of a step-over plan (``/obstacles/corners``), or None."""
    if "obstacles/corners" not in f:
        return None
    corners = read(f, "obstacles/corners", None)
    if corners.ndim != 3 or corners.shape[1:] != (8, 3):
        raise TrajectoryFileError(f"/obstacles/corners has shape {corners.shape}, expected (K, 8, 3)")
    return corners


def load_trajectory(path: str | Path, loader: Callable[[Any, Path], T]) -> T:
    """``loader(open file, path)`` on a checked trajectory file; every failure is one line naming the file.

    Raises:
        TrajectoryFileError: (exit 2) not an hwpg trajectory, newer format, truncated,
            corrupt, or datasets with the wrong shapes.
    """
    path = Path(path)
    with open_trajectory(path) as f:
        try:
            return loader(f, path)
        except TrajectoryFileError as exc:
            msg = str(exc)
            raise TrajectoryFileError(msg if msg.startswith(str(path)) else f"{path}: {msg}") from exc
        except HwpgError:
            raise
        except (OSError, KeyError, ValueError, TypeError, RuntimeError, IndexError) as exc:
            first = str(exc).splitlines()[0][:160] if str(exc) else type(exc).__name__
            raise TrajectoryFileError(f"{path}: corrupt HDF5 file ({first})") from exc
