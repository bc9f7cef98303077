"""The step stack (jrl-walkgen's StepStackHandler): step commands → a :class:`StepPlan`.

It plans the commands of :mod:`hwpg_cli.core.step_commands` (``:walkmode``, ``:stepseq``,
``:supportfoot``, ``:steps``, ``:arc``, ``:lastsupport``, ``:finish``) with the timing
parameters ``:singlesupporttime``, ``:doublesupporttime`` (walk modes 0 and 5).

``:stepseq`` hard-codes the foot spacing (jrl-walkgen's HRP-2 scripts write 0.19 m);
``:supportfoot`` … ``:steps`` … ``:lastsupport`` … ``:finish`` takes it from the robot's
reference pose, so the same script fits any robot.

Conventions (REFERENCE-BEHAVIOUR.md): each relative step is expressed in the
frame of the *new* support foot. The first step of a walk is not a swing: it
moves the ZMP from the world origin to the first support, and the sign of its y
picks that foot (y < 0: the right foot supports, the left swings first). Every
later step is a swing of the foot opposite the current support. The ZMP chain
starts at the origin and follows the steps; the feet start at the robot's real
soles and follow the same relative steps.
"""

from __future__ import annotations

import math

import hwpg_cli.core  # noqa: F401  (registers the core parameters read here)
from hwpg_cli.core.context import StageContext
from hwpg_cli.language.parser import ScriptState, StepInstruction
from hwpg_cli.steps.arc import arc_steps
from hwpg_cli.steps.base import register_step_planner
from hwpg_cli.steps.footsteps import LEFT, RIGHT, Footstep, Pose2D, RelativeStep, StepPlan, side_name

HANDLER = "step stack"

# the step commands (:walkmode, :stepseq, :supportfoot, …) and the timing parameters are the core's
# (hwpg_cli.core.step_commands, hwpg_cli.core.parameters): a script parses before this module loads


def relative_steps(state: ScriptState, half_spacing: float) -> list[RelativeStep]:
    """Expand the step instructions into relative steps.

    Args:
        half_spacing: half the distance between the feet [m] (HRP-2: 0.095), used
            by ``:supportfoot``, ``:arc`` and ``:lastsupport`` as jrl-walkgen uses 0.095.
    """
    if not state.steps:
        raise _no_walk(state)
    if not state.finished:
        first = state.steps[0]
        raise first.loc.error(f"the walk started by :{first.kind} is never finished (expected :finish after its steps)")
    out: list[RelativeStep] = []
    for ins in state.steps:
        if ins.kind == "stepseq":
            k = 5 if ins.walkmode == 5 else 3
            for i in range(0, len(ins.values), k):
                g = ins.values[i:i + k]
                locs = ins.arg_locs[i:i + k] or (ins.loc,) * k
                tss, tds = (g[3], g[4]) if k == 5 else (None, None)
                out.append(RelativeStep(g[0], g[1], g[2], locs[0], tss=tss, tds=tds, y_loc=locs[1]))
        elif ins.kind == "supportfoot":
            side = ins.values[0]
            out.append(RelativeStep(0.0, side * half_spacing, 0.0, ins.loc))
        elif ins.kind == "arc":
            if not out:
                raise ins.loc.error(":arc before any support foot (expected :supportfoot first)")
            out.extend(arc_steps(*ins.values, previous=out, half_spacing=half_spacing, loc=ins.loc))
        elif ins.kind == "steps":
            out.extend(_spaced_steps(ins, out, half_spacing))
        elif ins.kind == "lastsupport":
            if not out:
                raise ins.loc.error(":lastsupport with no support foot before it (expected :supportfoot first)")
            last_support = -1 if out[-1].y < 0 else 1  # the foot that just landed
            out.append(RelativeStep(0.0, -last_support * 2 * half_spacing, 0.0, ins.loc))
    if len(out) < 2:
        raise state.steps[0].loc.error("the walk has no swing (expected at least one step after the first, which "
                                       "only moves the ZMP onto the support foot)")
    return out


def _spaced_steps(ins: StepInstruction, before: list[RelativeStep], half_spacing: float) -> list[RelativeStep]:
    """``:steps x dy θ …``: swings whose y is the robot's foot spacing plus dy, on alternating sides."""
    if not before:
        raise ins.loc.error(":steps before any support foot (expected :supportfoot first)")
    k = 5 if ins.walkmode == 5 else 3
    support = -1 if before[-1].y < 0 else 1  # the foot that just landed
    out = []
    for i in range(0, len(ins.values), k):
        g = ins.values[i:i + k]
        locs = ins.arg_locs[i:i + k] or (ins.loc,) * k
        swing = -support
        y = swing * (2 * half_spacing + g[1])
        if y * swing <= 0:
            raise locs[1].error(f":steps dy {g[1]:g} m crosses the feet (expected dy > {-2 * half_spacing:g} m, "
                                f"the robot's foot spacing being {2 * half_spacing:g} m)")
        tss, tds = (g[3], g[4]) if k == 5 else (None, None)
        out.append(RelativeStep(g[0], y, g[2], locs[0], tss=tss, tds=tds, y_loc=locs[1]))
        support = swing
    return out


def _no_walk(state: ScriptState):
    from hwpg_cli.errors import ScriptError

    return ScriptError("the script plans no walk (expected :stepseq, or :supportfoot … :finish)",
                       file=state.file, line=1, col=1)


_ORIGIN = Pose2D(0.0, 0.0, 0.0)


def build_step_plan(rel: list[RelativeStep], left0: Pose2D, right0: Pose2D, tss: float, tds: float,
                    zmp_origin: Pose2D = _ORIGIN) -> StepPlan:
    """Chain relative steps into absolute footsteps (see the module docstring).

    Args:
        rel: relative steps; the first one only places the ZMP on the first support.
        left0, right0: initial sole poses.
        tss, tds: default single/double support times [s].
        zmp_origin: where the ZMP chain starts.
    """
    first = rel[0]
    if first.y == 0.0:
        raise first.where_y.error("the first step has y = 0 (expected y < 0 to start on the right foot, "
                              "y > 0 to start on the left foot)")
    support_side = RIGHT if first.y < 0 else LEFT
    if len(rel) < 2:
        raise first.loc.error("the walk has no swing (expected at least one step after the first, which only "
                              "moves the ZMP onto the support foot)")
    origin = zmp_origin
    zmp = origin.compose(first.x, first.y, math.radians(first.yaw))
    feet = {LEFT: left0, RIGHT: right0}
    steps: list[Footstep] = []
    for i, st in enumerate(rel[1:]):
        swing = -support_side
        if st.y * swing < 0:
            raise st.where_y.error(
                f"step {i + 1} puts the {side_name(swing)} foot on the {side_name(-swing)} side of the "
                f"{side_name(support_side)} foot (expected y {'>' if swing == LEFT else '<'} 0 for a "
                f"{side_name(swing)} step: steps alternate feet)")
        dyaw = math.radians(st.yaw)
        support = feet[support_side]
        target = support.compose(st.x, st.y, dyaw)
        zmp_next = zmp.compose(st.x, st.y, dyaw)
        steps.append(Footstep(
            index=i, side=swing, start=feet[swing], target=target, support=support, zmp_support=zmp,
            zmp_target=zmp_next, tss=st.tss if st.tss is not None else tss,
            tds=st.tds if st.tds is not None else tds, loc=st.loc))
        feet[swing] = target
        zmp = zmp_next
        support_side = swing
    return StepPlan(left0=left0, right0=right0, zmp_start=origin, first_support=RIGHT if first.y < 0 else LEFT,
                    steps=tuple(steps))


@register_step_planner(0, 5)
class StepStack:
    """Relative steps chained from the robot's initial feet (walk modes 0 and 5)."""

    name = HANDLER
    feet: str | None = None  # the algorithm's foot trajectories and posture
    posture: str | None = None

    @classmethod
    def from_context(cls, ctx: StageContext) -> StepStack:
        return cls()

    def build(self, ctx) -> StepPlan:
        rel = relative_steps(ctx.state, ctx.half_spacing)
        return build_step_plan(rel, ctx.left0, ctx.right0, ctx.params.tss, ctx.params.tds, ctx.zmp_origin)
