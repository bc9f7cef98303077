"""The step commands of the core: the walk a script describes, as :class:`StepInstruction` s.

``:walkmode``, ``:stepseq``, ``:supportfoot``, ``:steps``, ``:arc``, ``:lastsupport`` and
``:finish`` are registered here, by the core, so that a script's walk parses before any
strategy is loaded; the step planners (:mod:`hwpg_cli.steps.step_stack` for walk modes 0
and 5, :mod:`hwpg_cli.planners.step_over` for 2) turn the instructions into footsteps.
"""

from __future__ import annotations

from hwpg_cli.core.parameters import STEP_STACK as HANDLER
from hwpg_cli.language.parser import ScriptState, StepInstruction
from hwpg_cli.language.registry import REGISTRY, Arg, CommandSpec
from hwpg_cli.language.tokens import Location

#: walk modes this build understands; others say which issue/planner provides them
WALK_MODES = {0: "x y θ per step", 5: "x y θ tss tds per step"}


def _apply_walkmode(state: ScriptState, values: tuple, loc: Location) -> None:
    from hwpg_cli.steps.base import STEP_PLANNERS  # here: steps.base imports the core (its registry)

    mode = values[0]
    modes = set(WALK_MODES) | set(STEP_PLANNERS)  # the core's, and those of the planners loaded
    if mode not in modes:
        known = ", ".join(f"{m} ({WALK_MODES.get(m) or STEP_PLANNERS[m].name})" for m in sorted(modes))
        what = " (stepping over obstacles)" if mode == 2 else ""
        raise loc.error(f":walkmode {mode}{what} is not available in this version of hwpg (expected {known})")
    state.set("walkmode", mode, loc)


REGISTRY.register(CommandSpec(
    name="walkmode", args=(Arg("mode", int, minimum=0),), default=(0,), apply=_apply_walkmode,
    help="the walk: 0 = :stepseq x y θ per step, 2 = stepping over :obstacleparameters (x y θ), 5 = :stepseq x y "
         "θ tss tds per step; other modes are refused"), HANDLER)

#: a step offset beyond this is a typo, not a step (and 1e308 would overflow the geometry) [m]
MAX_STEP_OFFSET = 100.0
_TRIPLET = (Arg("x", float, "m", minimum=-MAX_STEP_OFFSET, maximum=MAX_STEP_OFFSET),
            Arg("y", float, "m", minimum=-MAX_STEP_OFFSET, maximum=MAX_STEP_OFFSET),
            Arg("theta", float, "deg", minimum=-3600.0, maximum=3600.0))
_QUINTUPLET = _TRIPLET + (Arg("tss", float, "s", positive=True), Arg("tds", float, "s", positive=True))


def _stepseq_schema(state: ScriptState) -> tuple[Arg, ...]:
    return _QUINTUPLET if state.values.get("walkmode", 0) == 5 else _TRIPLET


def _apply_stepseq(state: ScriptState, values: tuple, loc: Location) -> None:
    state.add_step(StepInstruction("stepseq", values, state.cmd_loc or loc, state.values.get("walkmode", 0),
                                   state.arg_locs))
    state.finished = True  # jrl-walkgen realizes a :stepseq at once


def _apply_step(kind: str):
    def apply(state: ScriptState, values: tuple, loc: Location) -> None:
        state.add_step(StepInstruction(kind, values, state.cmd_loc or loc, state.values.get("walkmode", 0),
                                       state.arg_locs))
    return apply


def _apply_finish(state: ScriptState, values: tuple, loc: Location) -> None:
    if not state.steps:
        raise loc.error(":finish with no step before it (expected :supportfoot, :arc or :stepseq first)")
    state.finished = True


REGISTRY.register(CommandSpec(
    name="stepseq", args=_TRIPLET, repeat=True, group_schema=_stepseq_schema, apply=_apply_stepseq,
    help="a whole walk: the first step moves the ZMP onto the first support (sign of y picks it), "
         "each later one is a swing, in the new support's frame"), HANDLER)
REGISTRY.register(CommandSpec(
    name="supportfoot", args=(Arg("side", int, one_of=(-1, 1)),), apply=_apply_step("supportfoot"),
    help="start a walk on support foot side (1 left, -1 right): the ZMP moves onto it"), HANDLER)
REGISTRY.register(CommandSpec(
    name="arc", args=(Arg("x", float, "m"), Arg("y", float, "m"), Arg("alpha", float, "deg", positive=True),
                      Arg("foot", int, one_of=(-1, 1))),
    apply=_apply_step("arc"),
    help="walk along an arc of radius R = √(x² + y²) (> half the feet spacing; centre on the left for y > 0, on "
         "the right for y < 0) through alpha degrees, in steps of 0.15 m; foot: the free foot, placed first "
         "(-1 right, 1 left); to turn on the spot use :stepseq steps with a yaw"),
    HANDLER)
_STEPS = (Arg("x", float, "m"), Arg("dy", float, "m"), Arg("theta", float, "deg"))


def _steps_schema(state: ScriptState) -> tuple[Arg, ...]:
    return _STEPS + _QUINTUPLET[3:] if state.values.get("walkmode", 0) == 5 else _STEPS


REGISTRY.register(CommandSpec(
    name="steps", args=_STEPS, repeat=True, group_schema=_steps_schema, apply=_apply_step("steps"),
    help="swings after :supportfoot, each in the support foot's frame: x forward, dy sideways beyond the "
         "robot's own foot spacing (> 0: wider), theta; the spacing comes from the robot's reference pose"),
    HANDLER)
REGISTRY.register(CommandSpec(
    name="lastsupport", args=(), apply=_apply_step("lastsupport"),
    help="a last step that brings the feet side by side"), HANDLER)
REGISTRY.register(CommandSpec(
    name="finish", args=(), apply=_apply_finish,
    help="end the walk built by :supportfoot / :arc / :lastsupport and plan it"), HANDLER)
