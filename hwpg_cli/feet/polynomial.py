"""jrl-walkgen's standard foot trajectories (FootTrajectoryGenerationStandard).

Within a single support of duration Tss, local time t = (k+1)·T:

- x, y: frozen for E = 0.05·Tss, a quintic (zero velocity and acceleration at
  both ends) over M = 0.9·Tss, then frozen on the target;
- yaw: a cubic over the same window;
- z: the quartic 16·h·s²(1−s)², s = t/Tss (apex h at mid-swing);
- pitch (``:omega ω``): 0 → ω (heel up, turning about the toe) over Tss/4,
  ω → −ω over Tss/2, −ω → 0 (toe up, about the heel) over Tss/4, smooth steps
  (jrl-walkgen: over E, M and E, with cubics); an ω the ankles' velocity
  limits cannot follow is refused (:mod:`hwpg_cli.feet.pitch_limits`). The
  sole turns about its front edge during the first turn and its back edge
  during the last (ω > 0; the other way round for ω < 0), so the toe or heel
  stays where the flat foot put it; in the air the turning line moves from
  one edge to the other smoothly.
"""

from __future__ import annotations

import functools
import math

import numpy as np

import hwpg_cli.core  # noqa: F401  (registers the core parameters read here)
from hwpg_cli.core.context import StageContext
from hwpg_cli.feet.base import FeetTrajectories, FootTrajectory, landed_until, register_foot_trajectory
from hwpg_cli.feet.pitch_limits import AnklePitch, check_omega, pitch_profile, pivot_profile, turn_time
from hwpg_cli.language.registry import REGISTRY
from hwpg_cli.robot.robot_file import SoleSpec
from hwpg_cli.steps.footsteps import LEFT, StepPlan
from hwpg_cli.steps.timeline import Timeline
from hwpg_cli.zmp.kajita import cubic_blend

NAME = "polynomial feet"
MODULATION = 0.9  # share of the single support in which x, y and yaw move

# :stepheight and :omega are core parameters (hwpg_cli.core.parameters), first read here
REGISTRY.handles("singlesupporttime", NAME)


def quintic_blend(s: np.ndarray) -> np.ndarray:
    """10s³ − 15s⁴ + 6s⁵ on s clipped to [0, 1]: zero velocity and acceleration at both ends."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10.0 + s * (-15.0 + 6.0 * s))


@functools.lru_cache(maxsize=64)  # a walk's steps share a few single-support times: one profile each
def swing_profile(tss: float, n: int, period: float, height: float, omega_deg: float):
    """The normalised swing of one single support (read-only arrays: they are shared between calls).

    Returns:
        (blend_xy, blend_yaw, z, pitch) over the n samples: horizontal and yaw
        progress in [0, 1], height [m], pitch [rad].
    """
    t = np.arange(1, n + 1) * period
    M = MODULATION * tss
    E = 0.5 * (tss - M)
    s = (t - E) / M
    bxy = quintic_blend(s)
    byaw = cubic_blend(s)
    u = np.clip(t / tss, 0.0, 1.0)
    z = 16.0 * height * u * u * (1.0 - u) ** 2
    w = math.radians(omega_deg)
    pitch = np.zeros(n) if w == 0.0 else pitch_profile(t, tss, w, turn_time(tss))
    for a in (bxy, byaw, z, pitch):
        a.flags.writeable = False
    return bxy, byaw, z, pitch


def pitch_offset(yaw: np.ndarray, pitch: np.ndarray, pivot: np.ndarray) -> np.ndarray:
    """Displacement [m] of the sole frame origin when the sole turns by ``pitch`` about the line x = ``pivot``."""
    dx_local = pivot * (1.0 - np.cos(pitch))
    dz = pivot * np.sin(pitch)
    return np.column_stack((np.cos(yaw) * dx_local, np.sin(yaw) * dx_local, dz))


def swing_pivot(tss: float, n: int, period: float, omega_deg: float, sole: SoleSpec) -> np.ndarray:
    """(n,) the line the sole turns about during one swing (:func:`~hwpg_cli.feet.pitch_limits.pivot_profile`)."""
    t = np.arange(1, n + 1) * period
    w = math.radians(omega_deg)
    return pivot_profile(t, tss, w, turn_time(tss), sole.xmax, sole.xmin)


def omega_ankles(ctx) -> tuple[AnklePitch, ...]:
    """The ankle pitch joints of a multibody robot when ``:omega`` is set (none otherwise)."""
    from hwpg_cli.core.context import is_multibody
    from hwpg_cli.feet.pitch_limits import ankle_pitches

    if ctx.params.omega == 0.0 or not is_multibody(ctx.robot):
        return ()
    return tuple(ankle_pitches(ctx.robot))


@register_foot_trajectory
class PolynomialFeet:
    """Quintic x/y, cubic yaw, quartic z, ``:omega`` pitch about the toe and heel."""

    name = NAME

    def __init__(self, step_height: float, omega: float, ankles: tuple[AnklePitch, ...] = (), where=None):
        """
        Args:
            step_height: swing apex [m].
            omega: toe/heel pitch [deg].
            ankles: the ankle pitch joints whose limits bound ``omega`` (none on a point mass).
            where: the script location of ``:omega``, for its refusal.
        """
        self.step_height = step_height
        self.omega = omega
        self.ankles = ankles
        self.where = where

    @classmethod
    def from_context(cls, ctx: StageContext) -> PolynomialFeet:
        return cls(ctx.params.step_height, ctx.params.omega, omega_ankles(ctx), ctx.state.where("omega"))

    def generate(self, plan: StepPlan, timeline: Timeline, sole: SoleSpec) -> FeetTrajectories:
        """The feet of ``plan``; an ``:omega`` the ankles cannot follow is refused first (exit 3)."""
        if self.where is not None:
            check_omega(self.omega, [st.tss for st in plan.steps], list(self.ankles), self.where)
        N, T = timeline.total, timeline.period
        feet = {}
        for side in (LEFT, -LEFT):
            p0 = plan.initial(side)
            pos = np.zeros((N, 3))
            yaw = np.empty(N)
            pitch = np.zeros(N)
            contact = np.ones(N, dtype=bool)
            pos[:, 0], pos[:, 1], yaw[:] = p0.x, p0.y, p0.yaw
            feet[side] = (pos, yaw, pitch, contact)
        for st, ph, until in zip(plan.steps, timeline.swings, landed_until(plan, timeline)):
            pos, yaw, pitch, contact = feet[st.side]
            n = ph.n_ss
            bxy, byaw, z, pt = swing_profile(st.tss, n, T, self.step_height, self.omega)
            sl = slice(ph.ss, ph.end)
            pos[sl, 0] = st.start.x + bxy * (st.target.x - st.start.x)
            pos[sl, 1] = st.start.y + bxy * (st.target.y - st.start.y)
            pos[sl, 2] = z
            yaw[sl] = st.start.yaw + byaw * (st.target.yaw - st.start.yaw)
            pitch[sl] = pt
            contact[sl] = False
            if self.omega != 0.0:
                pivot = swing_pivot(st.tss, n, T, self.omega, sole)
                pos[sl] += pitch_offset(yaw[sl], pt, pivot)
            # After landing the foot stays on its target until its next swing.
            rest = slice(ph.end, until)
            pos[rest, 0], pos[rest, 1], pos[rest, 2] = st.target.x, st.target.y, 0.0
            yaw[rest] = st.target.yaw
        trajs = {s: FootTrajectory(*feet[s]) for s in feet}
        return FeetTrajectories(left=trajs[LEFT], right=trajs[-LEFT])
