"""The named stages of a plan, each a function of typed data that returns new typed data.

    footsteps(ctx)                              → Footsteps  (plan, timeline, cart-table model, strategies)
    references(ctx, steps, algorithm)           → References (ZMP reference and feet, CoM-independent)
    stage1(ctx, steps, algorithm[, refs])       → Stage1     (ZMP reference, feet, stage-1 CoM)
    realization(ctx, steps, com, feet)          → Posture    (multibody robots)
    multibody_zmp(robot, posture, period)       → MultibodyMotion
    stage2(steps, com1, motion1)                → ComTrajectory (the second preview stage's CoM)

:meth:`hwpg_cli.pipeline.PatternGenerator.run` composes them (and is the only
place that knows their order); the step-over planner runs stage 1 and the
realization of each candidate through them. ``timed`` lets a caller time the
parts of a stage (``with timed("feet"): …``); the default times nothing.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from hwpg_cli.com.base import COM_GENERATORS, ComGenerator, ComProblem, ComTrajectory
from hwpg_cli.com.preview import GRAVITY, CartTable
from hwpg_cli.com.second_stage import second_stage_correction
from hwpg_cli.core.algorithms import Algorithm
from hwpg_cli.core.context import StageContext
from hwpg_cli.feet.base import FOOT_TRAJECTORIES, ComDependentFeet, FeetTrajectories, FootTrajectoryGenerator
from hwpg_cli.posture.base import POSTURE_REALIZERS, Posture, PostureRealizer
from hwpg_cli.steps.base import STEP_PLANNERS
from hwpg_cli.steps.footsteps import StepPlan
from hwpg_cli.steps.timeline import Timeline, build_timeline
from hwpg_cli.zmp.base import ZMP_REFERENCES, ZmpReference

if TYPE_CHECKING:  # (MultibodyRobot imports pinocchio)
    from hwpg_cli.robot.multibody import MultibodyRobot

Timer = Callable[[str], AbstractContextManager[object]]


def untimed(name: str) -> AbstractContextManager[object]:
    """The default timer: times nothing."""
    return contextlib.nullcontext()


@dataclass(frozen=True, eq=False)
class Footsteps:
    """The footsteps stage's result.

    Attributes:
        ctx: the stage context for the later stages (its CoM height is the plan's, when the planner chose one).
        plan: the footsteps; timeline: their samples.
        model: the cart-table model at the walk's CoM height.
        feet_strategy, posture_strategy: the strategies the later stages use (a planner may choose its own).
        time: (rows,) sample times [s], row k at (k+1)·T.
    """

    ctx: StageContext
    plan: StepPlan
    timeline: Timeline
    model: CartTable
    feet_strategy: str
    posture_strategy: str
    time: np.ndarray


@dataclass(frozen=True, eq=False)
class References:
    """What stage 1 tracks and moves the feet along, before any CoM (independent of the CoM height)."""

    zmp: ZmpReference
    feet: FeetTrajectories
    feet_generator: FootTrajectoryGenerator


@dataclass(frozen=True, eq=False)
class Stage1:
    """Stage 1's result: the ZMP reference, the feet (rows; after the CoM for CoM-dependent feet), the CoM.

    Attributes:
        problem: what the CoM generator solved; com_generator: the strategy that solved it (its own
            diagnostics, e.g. the PBW solver's statistics).
    """

    zmp: ZmpReference
    feet: FeetTrajectories
    com: ComTrajectory
    problem: ComProblem
    com_generator: ComGenerator


@dataclass(frozen=True, eq=False)
class MultibodyMotion:
    """A realized whole-body motion and its dynamics: velocities, accelerations, multibody ZMP [m] and CoM [m]."""

    posture: Posture
    v: np.ndarray
    a: np.ndarray
    zmp: np.ndarray
    com: np.ndarray


def footsteps(ctx: StageContext, algorithm: Algorithm) -> Footsteps:
    """Footsteps of the script's walk mode, their timeline and the cart-table model."""
    p = ctx.params
    planner = STEP_PLANNERS.create(p.walkmode, ctx)
    plan = planner.build(ctx)
    return steps_of(ctx, algorithm, plan, planner.feet, planner.posture)


def steps_of(ctx: StageContext, algorithm: Algorithm, plan: StepPlan, feet: str | None = None,
             posture: str | None = None) -> Footsteps:
    """The footsteps stage's result for a given plan (a planner's candidate, or :func:`footsteps`' plan)."""
    p = ctx.params
    if plan.com_height is not None:
        ctx = replace(ctx, com0=np.array([ctx.com0[0], ctx.com0[1], plan.com_height]))
    timeline = build_timeline(plan, p.period, p.preview_time, p.tds)
    model = CartTable(p.period, float(ctx.com0[2]), GRAVITY)
    time = (np.arange(timeline.rows) + 1) * p.period
    return Footsteps(ctx, plan, timeline, model, feet or algorithm.feet, posture or algorithm.posture, time)


def references(steps: Footsteps, algorithm: Algorithm, timed: Timer = untimed,
               feet_generator: FootTrajectoryGenerator | None = None) -> References:
    """The ZMP reference and the feet (cut to the walk's rows) of the footsteps.

    Args:
        feet_generator: the feet strategy, when the caller built it already (it plans many walks).
    """
    ctx, plan, tl = steps.ctx, steps.plan, steps.timeline
    with timed("zmp reference"):
        zmp = ZMP_REFERENCES.create(algorithm.zmp_reference, ctx).generate(plan, tl)
    with timed("feet"):
        gen = feet_generator or FOOT_TRAJECTORIES.create(steps.feet_strategy, ctx)
        feet = gen.generate(plan, tl, ctx.robot.spec.sole).rows(tl.rows)
    return References(zmp, feet, gen)


def stage1(steps: Footsteps, algorithm: Algorithm, refs: References | None = None,
           timed: Timer = untimed) -> Stage1:
    """The stage-1 CoM of the footsteps (``refs``: their references, when already built)."""
    ctx = steps.ctx
    refs = refs if refs is not None else references(steps, algorithm, timed)
    problem = ComProblem(steps.model, steps.timeline, steps.plan, refs.zmp, ctx.robot.spec.sole, ctx.com0,
                         dict(ctx.state.values))
    with timed("stage 1"):
        generator = COM_GENERATORS.create(algorithm.com_generator, ctx)
        com = generator.generate(problem)
    feet = refs.feet
    if isinstance(refs.feet_generator, ComDependentFeet):
        with timed("feet"):
            feet = refs.feet_generator.with_com(feet, com, steps.plan, steps.timeline)
    return Stage1(refs.zmp, feet, com, problem, generator)


def realization(steps: Footsteps, com: ComTrajectory, feet: FeetTrajectories,
                realizer: PostureRealizer | None = None) -> Posture:
    """Whole-body configurations that follow the CoM and the feet (a multibody robot's).

    Args:
        realizer: the posture strategy, when the caller built it already (it realizes many walks).
    """
    realizer = realizer or POSTURE_REALIZERS.create(steps.posture_strategy, steps.ctx)
    return realizer.realize(com.position, com.yaw, feet, steps.time)


def multibody_zmp(robot: MultibodyRobot, posture: Posture, period: float) -> MultibodyMotion:
    """The velocities, accelerations, multibody ZMP and CoM of a realized motion (period [s])."""
    from hwpg_cli.dynamics.multibody_zmp import differentiated_zmp

    v, a, zmp, com = differentiated_zmp(robot.model, posture.q, period)
    return MultibodyMotion(posture, v, a, zmp, com)


def stage2(steps: Footsteps, com1: ComTrajectory, motion1: MultibodyMotion) -> ComTrajectory:
    """The second preview stage: the stage-1 CoM corrected by the multibody ZMP's error."""
    d = second_stage_correction(steps.model, com1.zmp_reference - motion1.zmp, steps.timeline.preview)
    return replace(com1, position=com1.position + _xy(d[:, 0]), velocity=com1.velocity + _xy(d[:, 1]),
                   acceleration=com1.acceleration + _xy(d[:, 2]))


def _xy(a: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0], 3))
    out[:, :2] = a
    return out
