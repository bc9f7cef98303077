"""The facade of the pattern generator: the only place that knows the order of the stages.

footsteps → ZMP reference and feet → CoM (stage 1) → posture → multibody ZMP →
second preview stage → corrected posture → multibody ZMP of the final motion.

Which strategy runs at each stage is picked by name from the script
(``:SetAlgoForZmpTrajectory``, ``:walkmode``); strategies add themselves to their
family's registry, so a new one fits without editing this file.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hwpg_cli.com.base import COM_GENERATORS, ComProblem, ComTrajectory
from hwpg_cli.com.preview import GRAVITY, CartTable
from hwpg_cli.com.second_stage import second_stage_correction
from hwpg_cli.core import ALGORITHMS, Algorithm, StageContext, is_multibody
from hwpg_cli.feet.base import FOOT_TRAJECTORIES, FeetTrajectories, FootTrajectory
from hwpg_cli.language.parser import ScriptState
from hwpg_cli.parameters import WalkParameters, parameters_json, walk_parameters
from hwpg_cli.plugins import load_plugins
from hwpg_cli.posture.base import POSTURE_REALIZERS, Posture
from hwpg_cli.robot.robot_file import RobotSpec
from hwpg_cli.steps.base import STEP_PLANNERS
from hwpg_cli.steps.footsteps import Pose2D, StepPlan
from hwpg_cli.steps.timeline import Timeline, build_timeline
from hwpg_cli.zmp.base import ZMP_REFERENCES, ZmpReference

NAME = "pattern generator"


#: the former name of :class:`~hwpg_cli.core.context.StageContext`
StrategyContext = StageContext


@dataclass(frozen=True, eq=False)
class MultibodyMotion:
    """A realized whole-body motion and its dynamics."""

    posture: Posture
    v: np.ndarray
    a: np.ndarray
    zmp: np.ndarray
    com: np.ndarray


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Everything a plan produced (what the trajectory file stores).

    Attributes:
        time: (rows,) [s], row k at (k+1)·T.
        com: final CoM trajectory; com_stage1: the first stage's.
        zmp_reference: (rows, 2) what the CoM generator tracked.
        feet: sole trajectories (rows).
        motion: the final whole-body motion (None for a point-mass robot);
        motion_stage1: the one realized from the stage-1 CoM (two-stage plans).
        timings: wall time of each stage [s].
    """

    spec: RobotSpec
    robot: Any
    params: WalkParameters
    algorithm: Algorithm
    plan: StepPlan
    timeline: Timeline
    time: np.ndarray
    com: ComTrajectory
    com_stage1: ComTrajectory
    zmp: ZmpReference
    zmp_reference: np.ndarray
    feet: FeetTrajectories
    motion: MultibodyMotion | None
    motion_stage1: MultibodyMotion | None
    parameters_json: str
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def stages(self) -> int:
        return 2 if self.motion_stage1 is not None else 1


class PatternGenerator:
    """The facade: give it a robot and a parsed script, call :meth:`run`.

    Args:
        spec: the robot file.
        state: the parsed script (after ``--set`` overrides).
        robot: an already built robot for ``spec`` (batch runs reuse it).
    """

    def __init__(self, spec: RobotSpec, state: ScriptState, robot: Any = None):
        self.spec = spec
        self.state = state
        self.params = walk_parameters(state)
        self.algorithm = ALGORITHMS[self.params.algorithm]
        self.timings: dict[str, float] = {}
        #: called with a stage's name when it starts (hwpg plan's progress line)
        self.on_stage: Callable[[str], None] | None = None
        with self._timed("robot"):
            self.robot = robot if robot is not None else load_robot(spec)
        self.ctx = self._context()

    # -- set-up ---------------------------------------------------------------------------------
    def _context(self) -> StageContext:
        r = self.robot
        if is_multibody(r):
            left, right = r.sole_placements(r.q_ref)
            poses = [Pose2D(p.translation[0], p.translation[1], float(np.arctan2(p.rotation[1, 0], p.rotation[0, 0])))
                     for p in (left, right)]
            com_ref = r.com(r.q_ref)
        else:
            poses = [Pose2D(float(r.sole0[s][0]), float(r.sole0[s][1]), 0.0) for s in ("left", "right")]
            com_ref = r.com0.copy()
        zc = self.params.com_height if self.params.com_height is not None else float(com_ref[2])
        com0 = np.array([com_ref[0], com_ref[1], zc])
        half = 0.5 * float(np.hypot(poses[0].x - poses[1].x, poses[0].y - poses[1].y))
        origin = Pose2D(float(com0[0]), float(com0[1]), 0.0) if self.spec.zmp_start == "com" else Pose2D(0.0, 0.0, 0.0)
        return StageContext(self.state, self.params, r, poses[0], poses[1], half, com0, com_ref, origin)

    def _timed(self, name: str):
        gen = self

        class _T:
            def __enter__(self):
                if gen.on_stage is not None:
                    gen.on_stage(name)
                self.t = _time.perf_counter()

            def __exit__(self, *exc):
                gen.timings[name] = gen.timings.get(name, 0.0) + _time.perf_counter() - self.t
        return _T()

    # -- the stages -----------------------------------------------------------------------------
    def run(self) -> PlanResult:
        p, alg, ctx = self.params, self.algorithm, self.ctx
        model = CartTable(p.period, float(ctx.com0[2]), GRAVITY)
        with self._timed("footsteps"):
            planner = STEP_PLANNERS.create(p.walkmode, ctx)
            plan = planner.build(ctx)
            timeline = build_timeline(plan, p.period, p.preview_time, p.tds)
        if plan.com_height is not None:
            model = CartTable(p.period, plan.com_height, GRAVITY)
            ctx = self.ctx = replace(ctx, com0=np.array([ctx.com0[0], ctx.com0[1], plan.com_height]))
        feet_name = getattr(planner, "feet", None) or alg.feet
        posture_name = getattr(planner, "posture", None) or alg.posture
        rows = timeline.rows
        time = (np.arange(rows) + 1) * p.period
        with self._timed("zmp reference"):
            zmp = ZMP_REFERENCES.create(alg.zmp_reference, self.ctx).generate(plan, timeline)
        with self._timed("feet"):
            feet_gen = FOOT_TRAJECTORIES.create(feet_name, self.ctx)
            feet_all = feet_gen.generate(plan, timeline, self.spec.sole)
            feet = FeetTrajectories(_rows(feet_all.left, rows), _rows(feet_all.right, rows))
        problem = ComProblem(model, timeline, plan, zmp, self.spec.sole, ctx.com0, dict(self.state.values))
        with self._timed("stage 1"):
            com1 = COM_GENERATORS.create(alg.com_generator, self.ctx).generate(problem)
        if hasattr(feet_gen, "with_com"):
            with self._timed("feet"):
                feet = feet_gen.with_com(feet, com1, timeline)
        com, motion, motion1 = com1, None, None
        if is_multibody(self.robot):
            realizer = POSTURE_REALIZERS.create(posture_name, self.ctx)
            motion = self._realize(realizer, com1, feet, time, "stage 1")
            if alg.second_stage:
                motion1 = motion
                with self._timed("stage 2"):
                    dz = com1.zmp_reference - motion1.zmp
                    d = second_stage_correction(model, dz, timeline.preview)
                    com = ComTrajectory(
                        position=com1.position + _xy(d[:, 0]), velocity=com1.velocity + _xy(d[:, 1]),
                        acceleration=com1.acceleration + _xy(d[:, 2]), yaw=com1.yaw,
                        zmp_reference=com1.zmp_reference, extra=com1.extra)
                motion = self._realize(realizer, com, feet, time, "stage 2")
        return PlanResult(
            spec=self.spec, robot=self.robot, params=p, algorithm=alg, plan=plan, timeline=timeline, time=time,
            com=com, com_stage1=com1, zmp=zmp, zmp_reference=com.zmp_reference, feet=feet, motion=motion,
            motion_stage1=motion1, parameters_json=parameters_json(self.state), timings=dict(self.timings))

    def _realize(self, realizer, com: ComTrajectory, feet: FeetTrajectories, time: np.ndarray,
                 stage: str) -> MultibodyMotion:
        from hwpg_cli.dynamics.finite_differences import differentiate
        from hwpg_cli.dynamics.multibody_zmp import multibody_zmp

        r = self.robot
        with self._timed(f"posture ({stage})"):
            posture = realizer.realize(com.position, com.yaw, feet, time)
        with self._timed(f"multibody ZMP ({stage})"):
            v, a = differentiate(r.model, posture.q, self.params.period)
            zmp, com_mb = multibody_zmp(r.model, r.data, posture.q, v, a)
        return MultibodyMotion(posture, v, a, zmp, com_mb)


def _rows(f: FootTrajectory, rows: int) -> FootTrajectory:
    return FootTrajectory(f.position[:rows], f.yaw[:rows], f.pitch[:rows], f.contact[:rows],
                          {k: v[:rows] for k, v in f.extra.items()})


def _xy(a: np.ndarray) -> np.ndarray:
    out = np.zeros((a.shape[0], 3))
    out[:, :2] = a
    return out


def load_robot(spec: RobotSpec):
    """Build the robot a robot file describes."""
    if spec.multibody:
        from hwpg_cli.robot.multibody import MultibodyRobot

        return MultibodyRobot(spec)
    from hwpg_cli.robot.point_mass import PointMassRobot

    return PointMassRobot(spec)


load_plugins()  # the facade imports the strategies (never the other way)

