"""How the ZMP reference passes from one foot to the other: ``:zmpsmoothing``.

``support`` (the default): the reference joins the support points by smooth
steps ``10u³ − 15u⁴ + 6u⁵`` (:func:`blend`: zero velocity and acceleration at
both ends), each spanning its double support and ``a`` samples on either side
(:func:`spreads`). Inside the double support it lies on the segment between two
points of the two soles, hence in their convex hull; the ``a`` samples it
reaches into a single support stay ``:zmptransfermargin`` inside the stance
sole, and ``a`` is the largest (up to :data:`SPREAD`, the reach of jrl-walkgen's
window) for which they do. ``a = 1`` always fits (the samples next to the
double support are then the support points themselves): the reference is in
the support polygon at every sample whatever the length of the double support.
The spread keeps the transfer as gentle as jrl-walkgen's, so that the second
stage tracks it as closely: on Talos's listing 1 (20 ms double support) the
multibody ZMP stays 23 mm inside the polygon, 4.8 mm from the reference.

``jrl-walkgen``: jrl-walkgen's ZMPDiscretization, kept to reproduce its output
exactly: a linear ramp over the double support, then the sin² window of
:mod:`hwpg_cli.zmp.smoothing`, which trails the switch by about 15 ms: with a
short double support (20 ms) the reference is still under the lifted foot for
a few samples (docs/differences.md).

The default is the robot file's ``model.zmp_smoothing`` (``support``; the
point-mass ``hrp2-lipm``, which exists to reproduce jrl-walkgen's dumps, says
``jrl-walkgen``); a script's ``:zmpsmoothing`` overrides it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hwpg_cli.language.registry import Arg, parameter

COMMAND, MARGIN = "zmpsmoothing", "zmptransfermargin"
#: the longest reach of a ``support`` transfer into a single support [s]: jrl-walkgen's window
SPREAD = 0.05
SUPPORT, JRL = "support", "jrl-walkgen"


def zmp_smoothing(state, spec) -> str:
    """``:zmpsmoothing`` as the script set it, else the robot file's default (``model.zmp_smoothing``)."""
    return str(state.values[COMMAND]) if COMMAND in state.origin else spec.zmp_smoothing


parameter(COMMAND, Arg("smoothing", str, choices=(SUPPORT, JRL)), default=(SUPPORT,), handler="Kajita heuristic",
          help="how the ZMP reference passes to the new support foot: support: a smooth transfer around the "
               "double support, inside the support polygon at every sample; jrl-walkgen: jrl-walkgen's linear "
               "ramp and sin² smoothing, which trails a short double support, to reproduce its output exactly "
               "(default: the robot file's model.zmp_smoothing, support; jrl-walkgen on hrp2-lipm)")


def sole_margin(pose, sole, p: np.ndarray) -> np.ndarray:
    """Distance [m] of each point ``p`` (…, 2) inside the edge of the sole rectangle at ``pose`` (< 0 outside);
    ``pose``'s x, y [m] and yaw [rad] may be arrays that broadcast against ``p[..., 0]``."""
    c, s = np.cos(pose.yaw), np.sin(pose.yaw)
    dx, dy = p[..., 0] - pose.x, p[..., 1] - pose.y
    x, y = c * dx + s * dy, -s * dx + c * dy
    return np.minimum(np.minimum(x - sole.xmin, sole.xmax - x), np.minimum(y - sole.ymin, sole.ymax - y))


def blend(u: np.ndarray) -> np.ndarray:
    """The transfer's shape on u ∈ [0, 1] (clipped): 10u³ − 15u⁴ + 6u⁵, zero velocity and acceleration at both ends."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 + u * (-15.0 + 6.0 * u))


@dataclass(frozen=True)
class Poses:
    """Sole poses of several transfers, x, y [m] and yaw [rad] as (k, 1) arrays; ``down`` (k, 1): a
    sole is given (False: both feet are down there, no constraint)."""

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    down: np.ndarray

    @classmethod
    def of(cls, poses: Sequence[Any]) -> Poses:
        rows = np.array([(0.0, 0.0, 0.0) if p is None else (p.x, p.y, p.yaw) for p in poses]).reshape(-1, 3)
        down = np.array([p is not None for p in poses], bool)[:, None]
        return cls(rows[:, :1], rows[:, 1:2], rows[:, 2:], down)


def spreads(z0: np.ndarray, z1: np.ndarray, old: Poses, new: Poses, sole, margin: float, n_ds: np.ndarray,
            a_max: np.ndarray) -> np.ndarray:
    """How many samples ``a`` each of k transfers may reach into each neighbouring single support.

    Transfer i goes from ``z0[i]`` to ``z1[i]`` [m] (k, 2) over its double support of ``n_ds[i]``
    samples and ``a`` samples on each side, ``a <= a_max[i]``; its samples in a single support must
    stay ``margin`` [m] inside the stance sole (``old`` before, ``new`` after). The largest ``a``
    that fits, else 1: ``a = 1`` always fits (the samples just outside the double support are then
    exactly ``z0`` and ``z1``). All transfers and candidates at once.
    """
    a = np.arange(max(int(np.max(a_max, initial=1)), 1), 1, -1)[None, :]  # candidates, the largest first
    s = blend((a - 1) / (n_ds[:, None] + 2 * a - 1))[..., None]  # the largest step taken outside
    d = (z1 - z0)[:, None, :]
    fits = (a <= a_max[:, None]) & (~old.down | (sole_margin(old, sole, z0[:, None, :] + s * d) >= margin))
    fits &= ~new.down | (sole_margin(new, sole, z1[:, None, :] - s * d) >= margin)
    first = np.argmax(fits, axis=1)
    return np.where(fits.any(axis=1), a[0, first] if a.size else 1, 1)


def join_transfers(z0: np.ndarray, total: int, moves: list[tuple[int, int, np.ndarray]]) -> np.ndarray:
    """(total, 2) the reference [m] that starts at ``z0`` [m] and takes each step ``(k0, n, d)``
    (in time order, not overlapping) of ``d`` [m] from sample ``k0`` on, blended over ``n`` samples.

    Each sample is written once (linear in the walk's length); the level after each step is the
    running sum z0 + d1 + d2 + …, added in the same order as step by step.
    """
    ref = np.empty((total, 2))
    level, done = np.asarray(z0, dtype=float), 0
    for k0, n, d in moves:
        if k0 < done:  # spread() keeps every transfer within half of its single supports
            raise ValueError(f"ZMP transfers overlap at sample {k0} (the previous one ends at {done})")
        ref[done:k0] = level
        u = np.arange(n) / max(n - 1, 1)
        ref[k0:k0 + n] = level + blend(u)[:, None] * d
        level, done = level + d, k0 + n
    ref[done:] = level
    return ref


parameter(MARGIN, Arg("margin", float, "m", minimum=0.0), default=(0.02,), handler="Kajita heuristic",
          help="with :zmpsmoothing support, how far inside the stance sole's edge the ZMP reference stays "
               "where its transfer reaches into a single support (room for the multibody ZMP's tracking error)")
