"""hrpsys-base sequence files (``SequencePlayer.loadPattern``) from a trajectory file.

``PREFIX.pos``, ``.zmp``, ``.waist`` and ``.optionaldata``: plain text, one row per
sample, whitespace-separated, the first column the absolute time [s] (strictly
increasing); ``PREFIX.joints`` names the ``.pos`` columns. Conventions in
``docs/export.md`` and ``../shared/guide/CONVENTIONS.md``.

Every file is written to a temporary file beside its target first; only when all
are complete are they renamed into place (:func:`hwpg_cli.io.atomic.atomic_outputs`).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hwpg_cli.errors import BadInput, TrajectoryFileError
from hwpg_cli.geometry.rotations import quat_to_rpy
from hwpg_cli.io.atomic import atomic_outputs, write_bytes
from hwpg_cli.io.reading import text as attr_text

TIME_FORMAT = "%.6f"  # [s]: µs resolution
VALUE_FORMAT = "%.10f"  # [rad] or [m]
#: hrpsys end-effector names in the order of a typical ``end_effectors`` configuration
DEFAULT_LIMBS = ("rleg", "lleg", "rarm", "larm")
LIMB_SIDES = {"rleg": "right", "lleg": "left"}


def rpy_from_quaternion(quat: np.ndarray) -> np.ndarray:
    """(N, 3) roll, pitch, yaw [rad] of (N, 4) quaternions x, y, z, w: R = Rz(yaw) Ry(pitch) Rx(roll).

    The yaw is unwrapped (continuous across ±π), as hrpsys interpolates the columns.
    """
    rpy = quat_to_rpy(quat)
    rpy[:, 2] = np.unwrap(rpy[:, 2])
    return rpy


def remaining_times(contact: np.ndarray, time: np.ndarray) -> np.ndarray:
    """(N,) time [s] until the contact flag next changes (until the last sample if it never does)."""
    contact = np.asarray(contact, dtype=bool)
    n = contact.shape[0]
    change_at = np.full(n, time[-1] if n else 0.0)
    nxt = time[-1] if n else 0.0
    for k in range(n - 2, -1, -1):  # scan backwards: the next sample whose flag differs
        if contact[k + 1] != contact[k]:
            nxt = time[k + 1]
        change_at[k] = nxt
    return change_at - time


def _table(time: np.ndarray, values: np.ndarray, value_format: str = VALUE_FORMAT) -> str:
    # values that print as zero print as "0.0…", not "-0.0…"
    values = np.where(np.abs(values) < 0.5 * 10.0 ** -int(value_format[2:-1]), 0.0, values)
    buf = io.StringIO()
    fmt = " ".join([TIME_FORMAT] + [value_format] * values.shape[1])
    np.savetxt(buf, np.column_stack([time, values]), fmt=fmt)
    return buf.getvalue()


def hrpsys_tables(f, *, optionaldata: bool = True, limbs: Sequence[str] = DEFAULT_LIMBS) -> dict[str, str]:
    """The text of each hrpsys file, by suffix (``.pos``, ``.joints``, ``.zmp``, ``.waist``, ``.optionaldata``).

    Args:
        f: an open trajectory file (``open_trajectory``) or a mapping with the same paths
            and an ``attrs`` attribute.
        optionaldata: also build ``.optionaldata``.
        limbs: end effectors of ``.optionaldata``, in the robot's hrpsys order: ``rleg``
            and ``lleg`` follow the feet, any other limb is never in contact.

    Raises:
        BadInput: a point-mass plan (no joint angles) or bad ``limbs``.
    """
    path = getattr(f, "filename", "<trajectory>")
    if "joints/q" not in f:
        robot = f.attrs.get("robot", "?")
        raise BadInput(f"{path}: the hrpsys export needs joint angles (/joints), but this is a point-mass plan "
                       f"(robot {robot}); use --format csv")
    time = np.asarray(f["time"][()], dtype=float)
    if time.ndim != 1 or time.shape[0] == 0 or np.any(np.diff(time) <= 0):
        raise TrajectoryFileError(f"{path}: /time is not strictly increasing")
    printed = np.array([float(TIME_FORMAT % t) for t in time])
    if np.any(np.diff(printed) <= 0):
        raise BadInput(f"{path}: the control period is below the {TIME_FORMAT} resolution of the time column")
    q = np.asarray(f["joints/q"][()], dtype=float)
    names = [attr_text(n) for n in f["joints"].attrs.get("joint_names", [])]
    actuated = names[1:] if len(names) == q.shape[1] - 6 else [f"q{i}" for i in range(7, q.shape[1])]
    zmp = np.asarray(f["zmp/target_waist"][()], dtype=float)
    out = {
        ".pos": _table(time, q[:, 7:]),
        ".joints": "".join(f"{n}\n" for n in actuated),
        ".zmp": _table(time, zmp),
        ".waist": _table(time, np.column_stack([q[:, :3], rpy_from_quaternion(q[:, 3:7])])),
    }
    if optionaldata:
        bad = [x for x in limbs if not x]
        if not limbs or bad or len(set(limbs)) != len(limbs):
            raise BadInput(f"--limbs {','.join(limbs)}: expected distinct end-effector names, e.g. rleg,lleg,rarm,larm")
        flags, remaining = [], []
        for limb in limbs:
            side = LIMB_SIDES.get(limb)
            c = np.asarray(f[f"feet/{side}/contact"][()], dtype=bool) if side else np.zeros(time.shape[0], bool)
            flags.append(c.astype(float))
            remaining.append(remaining_times(c, time))
        buf = io.StringIO()
        fmt = " ".join([TIME_FORMAT] + ["%.0f"] * len(limbs) + [TIME_FORMAT] * len(limbs))
        np.savetxt(buf, np.column_stack([time] + flags + remaining), fmt=fmt)
        out[".optionaldata"] = buf.getvalue()
    return out


def export_hrpsys(f, prefix: str | Path, *, optionaldata: bool = True,
                  limbs: Sequence[str] = DEFAULT_LIMBS) -> list[Path]:
    """Write ``PREFIX.pos``, ``.joints``, ``.zmp``, ``.waist`` (and ``.optionaldata``); return the paths.

    Everything is computed before the first byte is written, and the files appear
    together (:func:`atomic_outputs`).
    """
    tables = hrpsys_tables(f, optionaldata=optionaldata, limbs=limbs)
    prefix = Path(prefix)
    paths = [prefix.with_name(prefix.name + suffix) for suffix in tables]
    with atomic_outputs(paths) as temps:
        for tmp, text in zip(temps, tables.values()):
            write_bytes(tmp, text.encode("ascii"))
    return paths
