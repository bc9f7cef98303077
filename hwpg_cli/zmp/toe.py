"""The ZMP reference of the passive toe-joint gait (Stasse et al., section 6.1.2, figure 6).

For a swing whose foot lands ahead of the support foot (a toe step,
:func:`hwpg_cli.feet.toe.toe_steps`):

- double support: the ZMP moves linearly from where it is (the toes of the old
  support foot) to the heel of the new support foot;
- single support: it moves linearly from the heel to the toe during the first
  ``:toeslope`` share of the single support, then stays on the toe, between the
  toe joint and the toe tip (``:toehold``), until touch-down: the body turns
  about the toe joint, heel lifted (:mod:`hwpg_cli.feet.toe`).

Other swings keep the support foot flat. The last swing (the feet come side by
side) and any backward, sideways or short step hold the ZMP on the sole's
centre as the flat gait does, except after a toe step, where the support foot
receives the ZMP at its toe joint line: the CoM arrives ahead of the foot, and
stopping it over the sole's centre would pull it back before the touch-down
(the front leg then runs out of reach first). The start and the end are
Kajita's: standing at the start point, then, after the last swing, a move to
the midpoint of the two feet's centres. All points are on the feet themselves
(the sole frame's x, the sole rectangle's centre in y), not on jrl-walkgen's ZMP
chain, so that they lie in the support polygon.

The whole is smoothed chunk by chunk by jrl-walkgen's sin² window
(:mod:`hwpg_cli.zmp.smoothing`), as the flat gait. The window averages the raw
reference over a few samples back and ahead, so the double-support ramp is
shaped for the *smoothed* ZMP to stay in the support polygon at every sample:
it starts at the touch-down and reaches the new heel ``back`` samples
(:func:`window_reach`) before the old foot lifts off. That needs a double
support of :func:`min_double_support` samples (0.045 s at 5 ms); a shorter one
is refused (exit 2) rather than planned with a ZMP outside the polygon.
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.core.context import StageContext
from hwpg_cli.feet.toe import HEEL_MARGIN, ToeParameters, sole_centre_y, sole_point, toe_parameters, toe_steps
from hwpg_cli.language.registry import REGISTRY
from hwpg_cli.steps.footsteps import StepPlan
from hwpg_cli.steps.timeline import Timeline
from hwpg_cli.zmp.base import ZmpReference, register_zmp_reference
from hwpg_cli.zmp.kajita import end_standing, start_standing, swing_yaw
from hwpg_cli.zmp.smoothing import LOOKAHEAD, ChunkSmoother, sin2_window

NAME = "Kajita toe heuristic"
_W_EPS = 1e-12


def window_reach(period: float) -> tuple[int, int]:
    """(back, ahead): a smoothed sample k is a weighted mean of raw samples k − back … k + ahead."""
    w = sin2_window(period)
    nz = np.flatnonzero(w > _W_EPS)
    return int(nz[-1]) - LOOKAHEAD, LOOKAHEAD - int(nz[0])


def min_double_support(period: float) -> int:
    """The shortest double support [samples] whose smoothed transfer stays in the support polygon."""
    back, _ = window_reach(period)
    return back + 2  # a ramp of at least 2 samples, then ``back`` samples on the new heel


@register_zmp_reference
class ToeZmpReference:
    """Heel to toe in single support, toes to heel in double support, smoothed."""

    name = NAME

    def __init__(self, toe: ToeParameters, sole, state):
        """
        Args:
            toe: the toe parameters.
            sole: the sole rectangle (robot file).
            state: the parsed script (to locate errors).
        """
        self.toe = toe
        self.sole = sole
        self.state = state

    @classmethod
    def from_context(cls, ctx: StageContext) -> ToeZmpReference:
        spec = ctx.robot.spec
        return cls(toe_parameters(spec, ctx.state.values, ctx.state), spec.sole, ctx.state)

    def check(self, plan: StepPlan, timeline: Timeline) -> None:
        """Refuse timings for which the smoothed reference would leave the support polygon."""
        T = timeline.period
        back, _ = window_reach(T)
        need = min_double_support(T)
        if self.state.values.get("omega", 0.0) != 0.0:
            raise self.state.error("omega", ":omega pitches the flat gait's polynomial feet; KajitaToe's feet "
                                            "turn about the toe joint (expected :omega 0 with KajitaToe)")
        for st, ph, toe_step in zip(plan.steps, timeline.swings, toe_steps(plan)):
            if ph.n_ds < need:
                msg = (f"swing {st.index}: a double support of {ph.n_ds * T:g} s is too short for the toe gait "
                       f"(expected at least {need * T:g} s at T = {T:g} s: the sin² smoothing of the ZMP transfer "
                       "from the toes to the heel would leave the support polygon)")
                if st.tds != self.state.values.get("doublesupporttime"):
                    raise st.loc.error(msg)
                raise self.state.error("doublesupporttime", msg, because_of="samplingperiod")
            n_slope = int(round(self.toe.slope * ph.n_ss))
            if toe_step and ph.n_ss - n_slope < back + 2:
                raise self.state.error("toeslope", f":toeslope {self.toe.slope:g} leaves "
                                                   f"{(ph.n_ss - n_slope) * T:g} s on the toe in swing {st.index} "
                                                   f"(expected at least {(back + 2) * T:g} s: a smaller share)")

    def generate(self, plan: StepPlan, timeline: Timeline) -> ZmpReference:
        self.check(plan, timeline)
        T = timeline.period
        back, _ = window_reach(T)
        toe, sole = self.toe, self.sole
        yc = sole_centre_y(sole)
        heel_x = sole.xmin + HEEL_MARGIN
        centre_x = 0.5 * (sole.xmin + sole.xmax)
        sm = ChunkSmoother(T, timeline.total)
        yaw = np.empty(timeline.total)
        th = start_standing(sm, plan, timeline, yaw)
        steps = toe_steps(plan)
        after_toe = False
        for st, ph, toe_step in zip(plan.steps, timeline.swings, steps):
            z0 = sm.last.copy()
            sup = st.support
            if toe_step:
                first, last = sole_point(sup, heel_x, yc), sole_point(sup, toe.zmp_point, yc)
                n_slope = int(round(toe.slope * ph.n_ss))
            else:
                first = last = sole_point(sup, toe.position if after_toe else centre_x, yc)
                n_slope = 0
            # double support: a ramp from the old toes, on the new heel ``back`` samples before lift-off
            n_ramp = ph.n_ds - back
            k = np.arange(1, n_ramp + 1)[:, None]
            ramp = z0 + k * (first - z0) / n_ramp
            on_heel = np.repeat(first[None, :], back, axis=0)
            # single support: heel → toe, then on the toe
            k = np.arange(1, n_slope + 1)[:, None]
            slope = first + k * (last - first) / max(n_slope, 1)
            hold = np.repeat(last[None, :], ph.n_ss - n_slope, axis=0)
            sm.push(np.concatenate((ramp, on_heel, slope, hold)))
            th = swing_yaw(yaw, ph, st, T, th)
            after_toe = toe_step
        last_step = plan.steps[-1]
        mid = 0.5 * (sole_point(last_step.support, centre_x, yc) + sole_point(last_step.target, centre_x, yc))
        end_standing(sm, timeline, yaw, th, mid)
        return ZmpReference(xy=sm.out, yaw=yaw)


for _name in ("singlesupporttime", "doublesupporttime"):
    REGISTRY.handles(_name, NAME)
