"""The arm-swing heuristic of ``:armparameters`` (jrl-walkgen, for walks without upper-body motion).

Each hand moves back when the foot on its side is ahead of the waist, and
forward when it is behind, which reduces the moment about the vertical axis:
hand Δx = −g · (X_max / 0.2) · d, with d the foot's forward distance from the
waist relative to the reference pose, in the waist frame, and X_max = 0.0907 m
(jrl-walkgen's arm stroke). The swing joint turns by hand Δx divided by its
hand-x sensitivity at the reference pose.
"""

from __future__ import annotations

import numpy as np

import hwpg_cli.core  # noqa: F401  (registers :armparameters)

NAME = "arm swing"
ARM_STROKE = 0.0907  # [m] X_max of jrl-walkgen's arm heuristic
GAIN_SCALE = 0.2  # [m] foot distance at which the stroke is reached with g = 1

# :armparameters is a core parameter (hwpg_cli.core.parameters), read here


def arm_swing_angles(gain: float, foot_ahead: np.ndarray, dx_dq: float) -> np.ndarray:
    """Swing-joint angle changes [rad] for the foot distances ``foot_ahead`` [m]."""
    hand_dx = -gain * (ARM_STROKE / GAIN_SCALE) * foot_ahead
    return hand_dx / dx_dq
