"""The step-planner family: the script's step commands → a :class:`StepPlan`.

A planner is chosen by ``:walkmode``. The step stack handles modes 0 and 5;
a planner that computes its own footholds (stepping over an obstacle, walk
mode 2) registers its mode here and is picked without changing the pipeline.
"""

from __future__ import annotations

from typing import Any, Protocol

from hwpg_cli.steps.footsteps import StepPlan


class StepPlanner(Protocol):
    """Builds the footsteps.

    A planner may also name the foot-trajectory and posture strategies its
    walks need (class attributes ``feet`` and ``posture``, strategy names or
    None): they replace the algorithm's for its walks. Stepping over an
    obstacle needs its own swing splines and upper-body motion.
    """

    name: str
    feet: str | None
    posture: str | None

    def build(self, ctx: Any) -> StepPlan:
        """Footsteps from the strategy context (script state, parameters, robot)."""
        ...


#: walk mode → planner class
STEP_PLANNERS: dict[int, type] = {}


def register_step_planner(*modes: int):
    def deco(cls: type) -> type:
        for m in modes:
            STEP_PLANNERS[m] = cls
        return cls
    return deco
