"""The second preview stage (jrl-walkgen's DoubleStagePreviewControlStrategy).

The ZMP error of the realized whole-body motion, ΔZMP = ZMP_ref − ZMP_multibody,
goes through a second preview controller (same gains) whose CoM correction
ΔCoM is added to the stage-1 CoM. jrl-walkgen runs it N_L samples behind the
first stage so that the error is known over the preview window; offline the
whole error is known, which is the same thing without the delay line.
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.com.preview import CartTable, preview_control, preview_gains


def second_stage_correction(model: CartTable, zmp_error: np.ndarray, preview_samples: int) -> np.ndarray:
    """CoM correction states for a ZMP error.

    Args:
        zmp_error: (rows, 2) ΔZMP [m].
        preview_samples: N_L.

    Returns:
        (rows, 3, 2) correction [m, m/s, m/s²], starting at rest at zero like jrl-walkgen's.
    """
    # Past the last row the robot stands still: the error keeps its last value.
    tail = np.repeat(zmp_error[-1:], preview_samples, axis=0)
    dz = np.concatenate((zmp_error, tail))
    return preview_control(model, dz, preview_samples, x0=np.zeros((3, 2)), integral0=np.zeros(2),
                           gains=preview_gains(model, preview_samples))
