"""Sole rectangles of a robot file: one per side, and the one the planner uses.

A robot file gives either one ``[sole]`` rectangle for both feet or
``[sole.left]`` and ``[sole.right]``, each in its own sole frame (the leg's
``sole_frame`` moved by ``sole_offset`` / ``sole_rpy``). Feet are seldom
symmetric about the frame the URDF gives them (Romeo's left sole spans
y = −0.056 … 0.071 m), so the planner's sole frame of each side is moved
sideways to the middle of its rectangle; the two rectangles are then the
same up to manufacturing asymmetry, and the planner uses their common part
(their intersection). Rectangles that differ by more than
:data:`SIDE_TOLERANCE` after centring are an error: the planner has one
support rectangle per foot shape.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hwpg_cli.errors import RobotFileError
from hwpg_cli.geometry.rotations import rpy_to_matrix

#: largest difference between the centred left and right rectangles [m]
SIDE_TOLERANCE = 0.005
_KEYS = ("xmin", "xmax", "ymin", "ymax")


@dataclass(frozen=True)
class SoleSpec:
    """A sole rectangle in the sole frame [m]."""

    xmin: float
    xmax: float
    ymin: float
    ymax: float

    @property
    def y_centre(self) -> float:
        return 0.5 * (self.ymin + self.ymax)


def _rect(t: object, key: str, source: str) -> SoleSpec:
    if not isinstance(t, dict):
        raise RobotFileError(f"{source}: missing table [{key}] (expected xmin, xmax, ymin, ymax [m])")
    vals = []
    for k in _KEYS:
        if k not in t:
            raise RobotFileError(f"{source}: missing key {key}.{k} (expected a number)")
        v = t[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise RobotFileError(f"{source}: {key}.{k} = {v!r} (expected float)")
        vals.append(float(v))
    s = SoleSpec(*vals)
    if not (s.xmin < s.xmax and s.ymin < s.ymax):
        raise RobotFileError(f"{source}: {key} rectangle is empty (expected xmin < xmax and ymin < ymax)")
    return s


def read_soles(data: dict, source: str) -> dict[str, SoleSpec]:
    """``{"left": rect, "right": rect}`` from ``[sole]`` or ``[sole.left]`` + ``[sole.right]``."""
    t = data.get("sole")
    if not isinstance(t, dict):
        raise RobotFileError(f"{source}: missing table [sole] (expected the tables of robots/talos.toml "
                             "or robots/hrp2-lipm.toml)")
    per_side = [k for k in ("left", "right") if k in t]
    if per_side:
        flat = [k for k in _KEYS if k in t]
        if flat or len(per_side) < 2:
            raise RobotFileError(f"{source}: [sole] has {', '.join(per_side + flat)} (expected either xmin, xmax, "
                                 "ymin, ymax for both feet, or the two tables [sole.left] and [sole.right])")
        return {s: _rect(t[s], f"sole.{s}", source) for s in ("left", "right")}
    one = _rect(t, "sole", source)
    return {"left": one, "right": one}


def planning_soles(soles: dict[str, SoleSpec], offsets: dict[str, tuple[float, ...]],
                   source: str) -> tuple[SoleSpec, dict[str, tuple[float, ...]]]:
    """The shared rectangle and each side's offset moved sideways to its rectangle's middle.

    Args:
        soles: the rectangles as written, per side [m].
        offsets: per side ``(x, y, z, roll, pitch, yaw)`` of the sole frame in the leg's frame.

    Returns:
        (the rectangle both centred soles share [m], the centred offsets).
    """
    centred = {}
    rects = {}
    for side, s in soles.items():
        yc = s.y_centre
        xyz = np.array(offsets[side][:3]) + rpy_to_matrix(offsets[side][3:]) @ np.array([0.0, yc, 0.0])
        centred[side] = tuple(float(v) for v in xyz) + tuple(offsets[side][3:])
        rects[side] = SoleSpec(s.xmin, s.xmax, s.ymin - yc, s.ymax - yc)
    a, b = rects["left"], rects["right"]
    diff = max(abs(getattr(a, k) - getattr(b, k)) for k in _KEYS)
    if diff > SIDE_TOLERANCE:
        raise RobotFileError(
            f"{source}: [sole.left] and [sole.right] differ by {diff * 1e3:.1f} mm once centred sideways (expected "
            f"feet of the same shape, to within {SIDE_TOLERANCE * 1e3:g} mm: left x {a.xmin:g} … {a.xmax:g}, width "
            f"{a.ymax - a.ymin:g}; right x {b.xmin:g} … {b.xmax:g}, width {b.ymax - b.ymin:g} m)")
    shared = SoleSpec(max(a.xmin, b.xmin), min(a.xmax, b.xmax), max(a.ymin, b.ymin), min(a.ymax, b.ymax))
    return shared, centred
