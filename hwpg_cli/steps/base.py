"""The step-planner family: the script's step commands → a :class:`StepPlan`.

A planner is chosen by ``:walkmode``. The step stack handles modes 0 and 5;
a planner that computes its own footholds (stepping over an obstacle, walk
mode 2) registers its mode here and is picked without changing the pipeline.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

from hwpg_cli.core.registry import Registry, Strategy
from hwpg_cli.steps.footsteps import StepPlan

if TYPE_CHECKING:
    from hwpg_cli.core.context import StageContext


class StepPlanner(Strategy, Protocol):
    """Builds the footsteps.

    A planner may also name the foot-trajectory and posture strategies its
    walks need (class attributes ``feet`` and ``posture``, strategy names or
    None): they replace the algorithm's for its walks. Stepping over an
    obstacle needs its own swing splines and upper-body motion.
    """

    @property
    def feet(self) -> str | None: ...

    @property
    def posture(self) -> str | None: ...

    def build(self, ctx: StageContext) -> StepPlan:
        """Footsteps from the strategy context (script state, parameters, robot)."""
        ...


#: walk mode → planner class
STEP_PLANNERS: Registry[int, StepPlanner] = Registry("step planner for walk mode")


def register_step_planner(*modes: int) -> Callable[[type[StepPlanner]], type[StepPlanner]]:
    def deco(cls: type[StepPlanner]) -> type[StepPlanner]:
        for m in modes:
            STEP_PLANNERS.add(m, cls)
        return cls
    return deco
