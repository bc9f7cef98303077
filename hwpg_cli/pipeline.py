"""The facade of the pattern generator: the only place that knows the order of the stages.

footsteps → ZMP reference and feet → CoM (stage 1) → posture → multibody ZMP →
second preview stage → corrected posture → multibody ZMP of the final motion.

The stages themselves are :mod:`hwpg_cli.core.stages`; which strategy runs at
each is picked by name from the script (``:SetAlgoForZmpTrajectory``,
``:walkmode``). Importing this module loads the strategies (the facade imports
them, never the other way), so that from Python::

    from hwpg_cli.pipeline import plan
    result = plan("commands/talos-listing1.txt", robot="talos")
    print(result.com.position[-1])
"""

from __future__ import annotations

import contextlib
import time as _time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hwpg_cli.com.base import ComTrajectory
from hwpg_cli.core import ALGORITHMS, Algorithm, StageContext, is_multibody, stages
from hwpg_cli.core.stages import MultibodyMotion
from hwpg_cli.feet.base import FeetTrajectories
from hwpg_cli.language.parser import ScriptState, parse_override, parse_text, read_script
from hwpg_cli.parameters import WalkParameters, parameters_json, walk_parameters
from hwpg_cli.plugins import load_plugins
from hwpg_cli.robot.robot_file import RobotSpec, load_robot_spec
from hwpg_cli.steps.footsteps import Pose2D, StepPlan
from hwpg_cli.steps.timeline import Timeline
from hwpg_cli.zmp.base import ZmpReference

__all__ = ["MultibodyMotion", "PatternGenerator", "PlanResult", "load_robot", "plan"]

NAME = "pattern generator"


#: the former name of :class:`~hwpg_cli.core.context.StageContext`
StrategyContext = StageContext


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Everything a plan produced (what the trajectory file stores).

    Attributes:
        time: (rows,) [s], row k at (k+1)·T.
        com: final CoM trajectory; com_stage1: the first stage's.
        zmp_reference: (rows, 2) what the CoM generator tracked.
        feet: sole trajectories (rows).
        motion: the final whole-body motion (None for a point-mass robot);
        motion_stage1: the one realized from the stage-1 CoM (two-stage plans), kept only when
            :class:`PatternGenerator` is asked to (``keep_stage1``: its q, v and a are 115
            doubles a sample on Talos, and the file stores only its ZMP).
        zmp_stage1: (rows, 2) the multibody ZMP of the stage-1 motion [m] (two-stage plans).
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
    zmp_stage1: np.ndarray | None = None

    @property
    def stages(self) -> int:
        return 2 if self.zmp_stage1 is not None else 1


class PatternGenerator:
    """The facade: give it a robot and a parsed script, call :meth:`run`.

    Args:
        spec: the robot file.
        state: the parsed script (after ``--set`` overrides).
        robot: an already built robot for ``spec`` (batch runs reuse it).
        keep_stage1: keep the whole-body motion of the first stage in the result
            (``PlanResult.motion_stage1``), not only its multibody ZMP.
    """

    def __init__(self, spec: RobotSpec, state: ScriptState, robot: Any = None, keep_stage1: bool = False):
        self.spec = spec
        self.keep_stage1 = keep_stage1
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

    @contextlib.contextmanager
    def _timed(self, name: str) -> Iterator[None]:
        if self.on_stage is not None:
            self.on_stage(name)
        t = _time.perf_counter()
        try:
            yield
        finally:
            self.timings[name] = self.timings.get(name, 0.0) + _time.perf_counter() - t

    # -- the stages -----------------------------------------------------------------------------
    def run(self) -> PlanResult:
        """Compose the stages (:mod:`hwpg_cli.core.stages`): the only place that knows their order."""
        p, alg = self.params, self.algorithm
        with self._timed("footsteps"):
            steps = stages.footsteps(self.ctx, alg)
        self.ctx = steps.ctx
        s1 = stages.stage1(steps, alg, timed=self._timed)
        com, motion, motion1, zmp1 = s1.com, None, None, None
        if is_multibody(self.robot):
            motion = self._realize(steps, s1.com, s1.feet, "stage 1")
            if alg.second_stage:
                motion1, zmp1 = motion, motion.zmp
                with self._timed("stage 2"):
                    com = stages.stage2(steps, s1.com, motion1)
                motion = None  # long walks: stage 1's q, v, a are freed before stage 2's exist
                if not self.keep_stage1:
                    motion1 = None
                motion = self._realize(steps, com, s1.feet, "stage 2")
        return PlanResult(
            spec=self.spec, robot=self.robot, params=p, algorithm=alg, plan=steps.plan, timeline=steps.timeline,
            time=steps.time, com=com, com_stage1=s1.com, zmp=s1.zmp, zmp_reference=com.zmp_reference, feet=s1.feet,
            motion=motion, motion_stage1=motion1, parameters_json=parameters_json(self.state),
            timings=dict(self.timings), zmp_stage1=zmp1)

    def _realize(self, steps: stages.Footsteps, com: ComTrajectory, feet: FeetTrajectories,
                 stage: str) -> MultibodyMotion:
        robot = self.robot
        assert is_multibody(robot)  # (run() realizes only multibody robots)
        with self._timed(f"posture ({stage})"):
            posture = stages.realization(steps, com, feet)
        with self._timed(f"multibody ZMP ({stage})"):
            return stages.multibody_zmp(robot, posture, self.params.period)


def load_robot(spec: RobotSpec):
    """Build the robot a robot file describes."""
    if spec.multibody:
        from hwpg_cli.robot.multibody import MultibodyRobot

        return MultibodyRobot(spec)
    from hwpg_cli.robot.point_mass import PointMassRobot

    return PointMassRobot(spec)


def plan(script: str | Path, robot: str = "talos", overrides: tuple[str, ...] = ()) -> PlanResult:
    """Plan a command script file as ``hwpg plan`` does, without writing or validating it.

    Args:
        script: the command script.
        robot: a robot name (``talos``, ``hrp2-lipm``, …) or a robot file, as ``--robot`` takes.
        overrides: ``name=value`` settings applied after the script, as ``--set`` takes.

    Raises:
        HwpgError: a one-line error (bad script, robot file, or a plan that is physically unacceptable).
    """
    from hwpg_cli.robot.walk_defaults import walk_defaults_state

    spec = load_robot_spec(robot)
    name, text = read_script(script)
    state = parse_text(text, name, state=walk_defaults_state(spec, name))
    for i, ov in enumerate(overrides, start=1):
        parse_override(ov, i, state)
    return PatternGenerator(spec, state).run()


load_plugins()  # the facade imports the strategies (never the other way)

