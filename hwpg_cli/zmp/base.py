"""The ZMP-reference family: one Protocol, a result type and a registry of strategies."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from hwpg_cli.core.registry import NamedRegistry, Strategy
from hwpg_cli.steps.footsteps import StepPlan
from hwpg_cli.steps.timeline import Timeline


@dataclass(frozen=True, eq=False)
class ZmpReference:
    """A ZMP reference over the whole timeline (all N samples, including the previewed tail).

    Attributes:
        xy: (N, 2) ZMP [m], world.
        yaw: (N,) yaw of the ZMP frame [rad] (the CoM and waist yaw follow it).
    """

    xy: np.ndarray
    yaw: np.ndarray


class ZmpReferenceGenerator(Strategy, Protocol):
    """Builds the ZMP reference of a step plan."""

    def generate(self, plan: StepPlan, timeline: Timeline) -> ZmpReference: ...


#: strategy name → class; strategies add themselves when their module is imported
ZMP_REFERENCES: NamedRegistry[ZmpReferenceGenerator] = NamedRegistry("ZMP reference")
register_zmp_reference = ZMP_REFERENCES.register
