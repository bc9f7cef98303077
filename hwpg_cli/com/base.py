"""The CoM-generation family: one Protocol, the problem it solves, its result, a registry."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from hwpg_cli.com.cart_table import CartTable
from hwpg_cli.core.registry import NamedRegistry, Strategy
from hwpg_cli.robot.robot_file import SoleSpec
from hwpg_cli.steps.footsteps import StepPlan
from hwpg_cli.steps.timeline import Timeline
from hwpg_cli.zmp.base import ZmpReference


@dataclass(frozen=True, eq=False)
class ComProblem:
    """What a CoM generator is given.

    Attributes:
        model: cart-table model (period, CoM height, gravity).
        timeline: the walk's samples (``timeline.rows`` rows are wanted).
        plan: the footsteps.
        zmp: the ZMP reference over all ``timeline.total`` samples.
        sole: the sole rectangle (for strategies that constrain the ZMP).
        com0: initial CoM [m] (at rest).
        values: the script's parameter values (strategies read their own).
    """

    model: CartTable
    timeline: Timeline
    plan: StepPlan
    zmp: ZmpReference
    sole: SoleSpec
    com0: np.ndarray
    values: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class ComTrajectory:
    """A CoM trajectory of ``rows`` samples (row k: state after period k+1).

    Attributes:
        position, velocity, acceleration: (rows, 3) [m, m/s, m/s²], world; z constant.
        yaw: (rows,) [rad].
        zmp_reference: (rows, 2) the ZMP reference the later stages track [m]: the
            heuristic reference for preview control, the planned ZMP for a QP.
        extra: strategy-specific results to store (name → (array, units, frame)).
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    yaw: np.ndarray
    zmp_reference: np.ndarray
    extra: dict = field(default_factory=dict)


class ComGenerator(Strategy, Protocol):
    """Builds the CoM trajectory (stage 1) of a :class:`ComProblem`."""

    def generate(self, problem: ComProblem) -> ComTrajectory: ...


#: strategy name → class; strategies add themselves when their module is imported
COM_GENERATORS: NamedRegistry[ComGenerator] = NamedRegistry("CoM generator")
register_com_generator = COM_GENERATORS.register
