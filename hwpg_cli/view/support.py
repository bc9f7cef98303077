"""Support polygons of a plan, phase by phase, for the 3D view.

A phase is a run of samples with the same feet in contact; its polygon is the
convex hull of the sole rectangles of those feet (``/feet/*/contact``, the
soles where ``/feet/*/position`` puts them in the middle of the phase).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hwpg_cli.geometry.polygons import convex_hull
from hwpg_cli.view.data import SIDES, ViewData
from hwpg_cli.view.scene import sole_corners


@dataclass(frozen=True)
class SupportPhase:
    """Feet in contact from ``t_start`` to ``t_end`` [s], and their support polygon (counter-clockwise) [m]."""

    t_start: float
    t_end: float
    polygon: tuple[tuple[float, float], ...]


def support_phases(data: ViewData) -> list[SupportPhase]:
    """The support phases of the plan in time order (phases with no foot in contact are left out)."""
    state = np.column_stack([data.contact[s] for s in SIDES])
    change = np.flatnonzero(np.any(state[1:] != state[:-1], axis=1)) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [data.n]]) - 1
    phases = []
    for a, b in zip(starts, ends, strict=True):
        feet = [s for i, s in enumerate(SIDES) if state[a, i]]
        if not feet:
            continue
        mid = (a + b) // 2
        corners = np.vstack([sole_corners(data, data.feet[s][mid], data.feet_orientation[s][mid])[:, :2]
                             for s in feet])
        hull = convex_hull(corners)
        phases.append(SupportPhase(float(data.time[a]), float(data.time[b]),
                                   tuple((float(x), float(y)) for x, y in hull)))
    return phases
