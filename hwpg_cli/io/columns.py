"""Column names of the multi-column datasets of a trajectory file (attribute ``columns``, comma-separated).

Every dataset whose rows have several values names them (``docs/hdf5.md``):
x y z for points and vectors, qx qy qz qw for quaternions, left right for the
per-foot validation series, the model's configuration and velocity components
for ``/joints/q``, ``/joints/v`` and ``/joints/a``. For a dataset of three
axes (polygons, box corners) the names are those of the last axis.
"""

from __future__ import annotations

from typing import Any

XYZ = ("x", "y", "z")
XY = ("x", "y")
QUATERNION = ("qx", "qy", "qz", "qw")
SIDES = ("left", "right")

#: dataset path (exact) → names of its columns, where the generic rules below do not say it
NAMED: dict[str, tuple[str, ...]] = {
    "obstacles/box": ("x", "y", "z", "theta", "h", "w", "d"),
    "step_over/search": ("com_height", "step_length", "outcome"),
    "step_over/swings": ("leading", "trailing"),
    "step_over/foot_pitch": ("leading", "trailing"),
}


def column_names(path: str, shape: tuple[int, ...]) -> tuple[str, ...] | None:
    """The names of the columns (last axis) of the dataset ``path`` of shape ``shape``, or None (one column)."""
    if len(shape) < 2 or shape[-1] < 2:
        return None
    width = shape[-1]
    names = NAMED.get(path)
    if names is None:
        leaf = path.rsplit("/", 1)[-1]
        if path.startswith("validation/") and width == 2:
            names = SIDES
        elif width == 4 and ("orientation" in leaf or "quat" in leaf):
            names = QUATERNION
        elif width == 3:
            names = XYZ
        elif width == 2:
            names = XY
    return names if names is not None and len(names) == width else None


def configuration_columns(model: Any) -> tuple[str, ...]:
    """Names of a pinocchio model's configuration components: the free flyer's x y z qx qy qz qw, then each joint."""
    out = [f"root_joint_{c}" for c in (*XYZ, *QUATERNION)]
    for j in range(2, model.njoints):
        out.extend(_component_names(model.names[j], model.joints[j].nq))
    return tuple(out)


def velocity_columns(model: Any) -> tuple[str, ...]:
    """Names of a pinocchio model's velocity components: the free flyer's vx vy vz wx wy wz (waist frame),
    then each joint."""
    out = [f"root_joint_{c}" for c in ("vx", "vy", "vz", "wx", "wy", "wz")]
    for j in range(2, model.njoints):
        out.extend(_component_names(model.names[j], model.joints[j].nv))
    return tuple(out)


def _component_names(name: str, count: int) -> list[str]:
    return [name] if count == 1 else [f"{name}_{i}" for i in range(count)]
