"""CoM by Kajita's preview control of the cart-table model (stage 1 of the two-stage scheme)."""

from __future__ import annotations

import numpy as np

import hwpg_cli.core  # noqa: F401  (registers the core parameters this strategy reads)
from hwpg_cli.com.base import ComProblem, ComTrajectory, register_com_generator
from hwpg_cli.com.preview import preview_control, preview_gains
from hwpg_cli.core.context import StageContext
from hwpg_cli.language.registry import REGISTRY

NAME = "Kajita preview control"

# :previewcontroltime and :comheight are core parameters (hwpg_cli.core.parameters), read here
REGISTRY.handles("previewcontroltime", "Kajita heuristic")


@register_com_generator
class KajitaPreviewCom:
    """The CoM that tracks the ZMP reference by preview control (gains from the DARE)."""

    name = NAME

    @classmethod
    def from_context(cls, ctx: StageContext) -> KajitaPreviewCom:
        return cls()

    def generate(self, problem: ComProblem) -> ComTrajectory:
        m, tl = problem.model, problem.timeline
        NL = tl.preview
        rows = tl.rows
        x0 = np.zeros((3, 2))
        x0[0] = problem.com0[:2]
        states = preview_control(m, problem.zmp.xy[: rows + NL], NL, x0=x0, gains=preview_gains(m, NL))
        return cart_table_trajectory(problem, states, problem.zmp.xy[:rows])


def cart_table_trajectory(problem: ComProblem, states: np.ndarray, zmp_reference: np.ndarray) -> ComTrajectory:
    """Pack (rows, 3, 2) cart-table states into a ComTrajectory at the model's height."""
    m = problem.model
    rows = states.shape[0]
    pos = np.empty((rows, 3))
    pos[:, :2] = states[:, 0, :]
    pos[:, 2] = m.com_height
    vel = np.zeros((rows, 3))
    vel[:, :2] = states[:, 1, :]
    acc = np.zeros((rows, 3))
    acc[:, :2] = states[:, 2, :]
    return ComTrajectory(position=pos, velocity=vel, acceleration=acc, yaw=problem.zmp.yaw[:rows].copy(),
                         zmp_reference=np.array(zmp_reference[:rows]))
