"""What every reader of a trajectory file may assume: types, shapes, sizes and finite values.

``open_trajectory`` runs :func:`check_contents` on every file it opens, so plot,
simulate, validate and export all refuse (exit 2, one line) a dataset that is a
group, of strings or complex numbers, larger than :data:`MAX_VALUES` (a /time of
more than :data:`MAX_ROWS` rows), or whose compressed chunks do not decode, and a
dataset of the plan (:data:`SHAPES`) of the wrong shape or holding NaN or
infinity, before any of them computes anything from it. Other datasets may hold
NaN by design (the samples ``/simulation`` did not simulate, the separators of
``/pbw/polygons``); the CSV export writes them as empty cells.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hwpg_cli.errors import TrajectoryFileError

#: the most samples a file may hold: 2.8 h at a 5 ms control period (a larger
#: declared size is a broken or hostile file, not a walk)
MAX_ROWS = 2_000_000
#: the most values of one dataset (800 MB of doubles)
MAX_VALUES = 100_000_000
#: datasets whose values may be infinite (a continuous joint has no position limit)
_INF_ALLOWED = ("joints/limits/",)

#: known datasets: name → trailing shape ("n": /time's rows, "m": footsteps, "q"/"v": joint coordinates)
SHAPES: dict[str, tuple[str | int, ...]] = {
    "time": ("n",),
    **{f"com/{k}": ("n", 3) for k in ("position", "velocity", "acceleration", "position_stage1", "multibody")},
    "com/yaw": ("n",),
    **{f"zmp/{k}": ("n", 2) for k in ("reference", "multibody", "multibody_stage1")},
    "zmp/target_waist": ("n", 3),
    **{f"feet/{s}/{k}": ("n", 3) for s in ("left", "right") for k in ("position",)},
    **{f"feet/{s}/{k}": ("n", 4) for s in ("left", "right") for k in ("orientation",)},
    **{f"feet/{s}/{k}": ("n",) for s in ("left", "right") for k in ("yaw", "pitch", "contact")},
    "footsteps/position": ("m", 3),
    **{f"footsteps/{k}": ("m",) for k in ("side", "yaw", "t_land", "t_liftoff")},
    "joints/q": ("n", "q"),
    "joints/v": ("n", "v"),
    "joints/a": ("n", "v"),
    **{f"joints/limits/{k}": ("j",) for k in ("lower", "upper", "velocity", "effort")},
}


def _fail(path: Path, message: str) -> TrajectoryFileError:
    return TrajectoryFileError(f"{path}: {message}")


def check_contents(f, path: Path) -> None:
    """Check every dataset of an open file (see the module docstring); raise a one-line error."""
    import h5py

    for name in ("time", "footsteps/position", "joints/q"):
        if name in f and not isinstance(f[name], h5py.Dataset):
            raise _fail(path, f"/{name} is a group (expected a dataset)")
    sizes = {"n": f["time"].shape[0] if f["time"].ndim == 1 else -1,
             "m": f["footsteps/position"].shape[0] if f["footsteps/position"].ndim >= 1 else -1}
    if "joints/q" in f and f["joints/q"].ndim == 2:
        nq = f["joints/q"].shape[1]
        sizes.update(q=nq, v=nq - 1, j=nq - 7)
    if not 2 <= sizes["n"] <= MAX_ROWS:
        raise _fail(path, f"/time has shape {f['time'].shape} (expected a vector of 2 to {MAX_ROWS} samples)")
    if "q" in sizes and sizes["q"] < 8:
        raise _fail(path, f"/joints/q has {sizes['q']} columns (expected 7 free-flyer coordinates and joints)")
    names: list[str] = []
    f.visit(names.append)
    for name in names:
        obj = f.get(name)
        if isinstance(obj, h5py.Dataset):
            _check_dataset(obj, name, sizes, path)
        elif name in SHAPES:
            raise _fail(path, f"/{name} is a group (expected a dataset)")
    _check_time(np.asarray(f["time"][()]), path)
    _check_attrs(f, path, sizes)


def _check_dataset(d, name: str, sizes: dict[str, int], path: Path) -> None:
    if d.dtype.kind not in "biuf":
        raise _fail(path, f"/{name} holds {d.dtype} values (expected numbers)")
    if d.size > MAX_VALUES:
        raise _fail(path, f"/{name} declares {d.size} values (expected at most {MAX_VALUES})")
    want = SHAPES.get(name)
    if want is not None:
        expected = tuple(sizes.get(k, -1) if isinstance(k, str) else k for k in want)
        if d.shape != expected:
            shown = "(" + ", ".join(f"{k}={sizes.get(k, '?')}" if isinstance(k, str) else str(k) for k in want) + ")"
            raise _fail(path, f"/{name} has shape {d.shape} (expected {shown})")
    try:
        values = d[()]
    except (OSError, RuntimeError, ValueError) as exc:
        first = str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__
        raise _fail(path, f"/{name} cannot be read: corrupt data ({first})") from None
    if d.dtype.kind == "f" and want is not None:
        bad = np.isnan(values) if name.startswith(_INF_ALLOWED) else ~np.isfinite(values)
        if np.any(bad):
            raise _fail(path, f"/{name} holds NaN or infinite values (expected finite numbers)")


def _check_time(time: np.ndarray, path: Path) -> None:
    if not np.all(np.diff(time) > 0):
        raise _fail(path, "/time is not strictly increasing")


def _check_attrs(f, path: Path, sizes: dict[str, int]) -> None:
    period = f.attrs.get("control_period")
    if period is not None:
        try:
            ok = float(period) > 0 and np.isfinite(float(period))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise _fail(path, f"attribute control_period={period!r} (expected a finite period > 0 [s])")
    if "q" in sizes and "joints" in f:
        names = f["joints"].attrs.get("joint_names")
        if names is None or np.ndim(names) != 1 or len(names) != sizes["q"] - 6:
            count = "none" if names is None else (len(names) if np.ndim(names) == 1 else "not a list")
            raise _fail(path, f"/joints/q has {sizes['q'] - 7} joint coordinates and /joints has {count} "
                              f"joint_names (expected root_joint and one name per joint)")
