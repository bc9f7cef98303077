"""The second preview stage (jrl-walkgen's DoubleStagePreviewControlStrategy).

The ZMP error of the realized whole-body motion, ΔZMP = ZMP_ref − ZMP_multibody,
goes through a second preview controller (same gains) whose CoM correction
ΔCoM is added to the stage-1 CoM. jrl-walkgen runs it N_L samples behind the
first stage so that the error is known over the preview window; offline the
whole error is known, which is the same thing without the delay line.
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.com.cart_table import CartTable
from hwpg_cli.com.preview import preview_control, preview_gains


def second_stage_correction(model: CartTable, zmp_error: np.ndarray, preview_samples: int) -> np.ndarray:
    """CoM correction states for a ZMP error.

    Args:
        zmp_error: (rows, 2) ΔZMP [m].
        preview_samples: N_L.

    Returns:
        (rows, 3, 2) correction [m, m/s, m/s²], starting at rest on the initial error.
    """
    # Past the last row the robot stands still: the error keeps its last value.
    tail = np.repeat(zmp_error[-1:], preview_samples, axis=0)
    dz = np.concatenate((zmp_error, tail))
    # jrl-walkgen starts the correction at rest at zero. When the standing robot's
    # whole-body CoM is not above the planned one (a :comheight other than the
    # reference pose's bends the knees and moves it), the error is not zero at
    # t = 0 and that start jerks the CoM: a 14 cm multibody-ZMP spike on listing 1
    # at :comheight 0.837. Starting at rest on the initial error shifts the
    # standing robot instead, which is what the error asks for.
    return preview_control(model, dz, preview_samples, gains=preview_gains(model, preview_samples))
