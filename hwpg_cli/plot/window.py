"""``hwpg plot --from T0 --to T1``: every figure drawn over a time window of the plan.

The window keeps the samples with T0 ≤ t ≤ T1 of every per-sample series and
the footsteps that stand at some time in it; everything else (obstacles,
polygons, limits) is kept as it is.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hwpg_cli.errors import OptionError
from hwpg_cli.plot.data import Footsteps, PlotData


def _rows(a: np.ndarray | None, keep: np.ndarray) -> np.ndarray | None:
    return None if a is None else a[keep]


def _sides(d: dict[str, np.ndarray] | None, keep: np.ndarray) -> dict[str, np.ndarray] | None:
    return None if d is None else {k: v[keep] for k, v in d.items()}


def time_window(data: PlotData, start: float | None, stop: float | None) -> PlotData:
    """The plot data restricted to ``start ≤ t ≤ stop`` [s] (None: the plan's first or last sample).

    Raises:
        OptionError: the window is empty or reversed.
    """
    if start is None and stop is None:
        return data
    t = data.time
    lo = t[0] if start is None else start
    hi = t[-1] if stop is None else stop
    keep = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    if hi < lo or np.count_nonzero(keep) < 2:
        raise OptionError(f"--from {lo:g} --to {hi:g}: fewer than two samples in the window (the plan spans "
                          f"{t[0]:g} to {t[-1]:g} s; expected --from < --to inside it)")
    fs = data.footsteps
    standing = (np.nan_to_num(fs.t_liftoff, nan=np.inf) >= lo) & (np.nan_to_num(fs.t_land, nan=-np.inf) <= hi)
    footsteps = Footsteps(fs.position[standing], fs.yaw[standing], fs.side[standing], fs.t_land[standing],
                          fs.t_liftoff[standing], fs.sole)
    joints = data.joints
    if joints is not None:
        joints = replace(joints, q={k: v[keep] for k, v in joints.q.items()})
    sim = data.simulation
    if sim is not None:
        sim = replace(sim, base_position=sim.base_position[keep], com=_rows(sim.com, keep), cop=_rows(sim.cop, keep),
                      contact_force=_sides(sim.contact_force, keep), tilt=_rows(sim.tilt, keep))
    return replace(data, time=t[keep], com=data.com[keep], zmp_ref=data.zmp_ref[keep],
                   feet=_sides(data.feet, keep) or {}, contact=_sides(data.contact, keep),
                   pitch=_sides(data.pitch, keep), footsteps=footsteps, zmp_mb=_rows(data.zmp_mb, keep),
                   zmp_mb_stage1=_rows(data.zmp_mb_stage1, keep), waist=_rows(data.waist, keep), joints=joints,
                   simulation=sim)


def window_rows(path, time: np.ndarray) -> np.ndarray:
    """Rows of the file ``path``'s samples that a (possibly windowed) ``time`` shows, as a boolean mask.

    For figures that read more series from the file themselves (the validation margins).
    """
    import h5py

    with h5py.File(path, "r") as f:
        full = np.asarray(f["time"][()], float)
    return (full >= time[0] - 1e-9) & (full <= time[-1] + 1e-9)
