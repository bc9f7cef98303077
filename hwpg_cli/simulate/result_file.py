"""Writing the ``/simulation`` group (layout in ``docs/simulate.md``), atomically.

The input is copied to a temporary file in the output's folder, the group is
(re)written in the copy, and the copy is renamed onto the output: the input is
never left half-modified, and an interrupted run leaves nothing behind.
"""

from __future__ import annotations

import datetime
import importlib.metadata
from pathlib import Path

import numpy as np

from hwpg_cli import __version__
from hwpg_cli.io.atomic import atomic_output
from hwpg_cli.io.reading import text
from hwpg_cli.simulate import verdict as thresholds
from hwpg_cli.simulate.world import GRAVITY, PLACEMENT_CLEARANCE

GROUP = "simulation"


def pybullet_version() -> str:
    try:
        return importlib.metadata.version("pybullet")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - pybullet always installed here
        return "unknown"


def simulation_datasets(plan, rec, series) -> dict[str, tuple[np.ndarray, str, str, dict]]:
    """``name → (values, units, frame, extra attributes)`` of the group's datasets."""
    xyzw = {"quat_order": "xyzw"}
    return {
        "time": (plan.time, "s", "", {}),
        "simulated": (rec.simulated, "", "", {"meaning": "False after the replay stopped (a fall)"}),
        "base_position": (rec.base_position, "m", "world", {}),
        "base_orientation": (rec.base_orientation, "", "world", xyzw),
        "com": (rec.com, "m", "world", {}),
        "cop": (rec.cop, "m", "world", {}),
        "cop_left": (rec.cop_left, "m", "world", {}),
        "cop_right": (rec.cop_right, "m", "world", {}),
        "contact_force_left": (rec.force_left, "N", "world", {}),
        "contact_force_right": (rec.force_right, "N", "world", {}),
        "sole_left_position": (rec.sole_left, "m", "world", {}),
        "sole_right_position": (rec.sole_right, "m", "world", {}),
        "slip_left": (series["slip_left"], "m", "world", {}),
        "slip_right": (series["slip_right"], "m", "world", {}),
        "tilt": (series["tilt"], "rad", "", {}),
        "cop_zmp_distance": (series["cop_zmp_distance"], "m", "world", {}),
        "joint_positions": (rec.joint_positions, "rad", "", {"joint_names": list(plan.joint_names)}),
    }


def simulation_attrs(plan, rec, verdict, options) -> dict[str, object]:
    attrs: dict[str, object] = dict(verdict.as_attrs())
    attrs.update({
        "pybullet_version": pybullet_version(),
        "hwpg_version": __version__,
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "time_step": options.dt,
        "controller": "position",
        "position_gain": options.kp,
        "velocity_gain": options.kd,
        "effort_limits": "urdf",
        "solver_iterations": options.solver_iterations,
        "friction": options.friction,
        "gravity": GRAVITY,
        "settle_time": options.settle,
        "feet": options.feet,
        "welded_joints": ",".join(rec.welded),
        "placement_offset": rec.placement_offset,
        "placement_clearance": PLACEMENT_CLEARANCE,
        "fall_height_fraction": thresholds.FALL_HEIGHT_FRACTION,
        "fall_tilt": float(np.radians(thresholds.FALL_TILT_DEG)),
        "fall_tail": options.fall_tail,
        "min_support_fraction": thresholds.MIN_SUPPORT_FRACTION,
        "slip_contact_fraction": thresholds.SLIP_CONTACT_FRACTION,
        "mass": rec.mass,
        "simulated_until": float(plan.time[np.flatnonzero(rec.simulated)[-1]]),
        "wall_time": rec.wall_time,
    })
    return attrs


def write_simulation(src: Path, dst: Path, datasets: dict, attrs: dict) -> None:
    """Copy ``src`` to ``dst`` (which may be ``src``) with a fresh ``/simulation`` group."""
    from hwpg_cli.io.h5image import hdf5_in_memory

    src, dst = Path(src), Path(dst)
    with atomic_output(dst) as tmp, hdf5_in_memory(tmp, source=src) as f:
        time_scale = f["time"] if "time" in f and f["time"].is_scale else None
        if GROUP in f:
            _remove_group(f, time_scale)
        g = f.create_group(GROUP, track_order=True)
        for key, value in attrs.items():
            g.attrs[key] = value
        n = f["time"].shape[0] if "time" in f else None
        for name, (values, units, frame, extra) in datasets.items():
            values = np.asarray(values)
            big = values.size > 256
            ds = g.create_dataset(name, data=values, compression="gzip" if big else None,
                                  compression_opts=4 if big else None, shuffle=big)
            ds.attrs["units"], ds.attrs["frame"] = units, frame
            for key, value in extra.items():
                ds.attrs[key] = value
            columns = _columns(f, name, values.shape)
            if columns and "columns" not in extra:
                ds.attrs["columns"] = ",".join(columns)
            if time_scale is not None and values.ndim >= 1 and values.shape[0] == n:
                ds.dims[0].attach_scale(time_scale)


def _remove_group(f, time_scale) -> None:
    """Delete the old group, detaching ``/time`` first so that it keeps no dangling references."""
    import h5py

    old = f[GROUP]
    if time_scale is not None:
        for obj in old.values():
            if isinstance(obj, h5py.Dataset) and obj.ndim >= 1:
                try:
                    if any(s == time_scale for s in obj.dims[0].values()):
                        obj.dims[0].detach_scale(time_scale)
                except (RuntimeError, ValueError, KeyError):
                    pass
    del f[GROUP]


def _columns(f, name: str, shape: tuple[int, ...]) -> tuple[str, ...] | None:
    """``columns`` of ``/simulation/<name>``: the generic names, or the actuated joints of ``/joints``."""
    from hwpg_cli.io.columns import column_names

    if name == "joint_positions" and "joints" in f:
        joints = [text(j) for j in f["joints"].attrs.get("joint_names", [])]
        return tuple(joints[1:]) if len(shape) == 2 and len(joints) - 1 == shape[1] else None
    return column_names(f"{GROUP}/{name}", shape)
