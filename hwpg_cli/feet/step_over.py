"""Swings over an obstacle by clamped cubic splines (paper section 6.2.2, figure 8).

The two swings that cross the obstacle (the first swing whose start lies before
its front face and whose target lies past its back face leads; the next one of
the other foot trails) follow splines in the obstacle frame (u along the
crossing from the front face, z up); every other swing is jrl-walkgen's
polynomial swing (:mod:`hwpg_cli.feet.polynomial`). Within a single support of
duration Tss, with the control-point times t_a = f_a·Tss/5, t_b = f_b·Tss/5 of
``:TimeDistributeParameters``:

- u(t): frozen for 0.05·Tss, then a clamped cubic spline (zero velocity at both
  ends) through the start, the point where the foot's toe is ``margin`` before
  the front face (at t_a), the point where its heel is ``margin`` past the back
  face (at t_b), and the target, then frozen. A foot that starts within 5 cm of
  the front face rises in place until t_a, and so does the trailing foot always
  (its heel lifts first, as in toe-off, while its shank clears the front edge);
  a foot that lands within 5 cm of the back face is over its target at t_b and
  descends. Where the C² spline would turn back toward the obstacle, its knot
  velocities become monotone ones (C¹);
- pitch(t): a clamped cubic spline 0 → pitch_a (t_a) → pitch_b (t_b) → 0 (touch-down);
  positive pitch turns the toe down (the trailing foot lifts its heel first,
  as in toe-off, and crosses toe down, which its ankle and knee can reach);
- z(t): the height of the foot's lowest point, a clamped cubic spline
  0 → top + margin (t_a) → top + margin + apex (midway) → top + margin (t_b) → 0,
  zero velocity at lift-off and touch-down; the sole frame sits above that
  point by what the pitch lowers the toe or heel, so a pitched foot turns about
  its lowest edge. The knots are raised until no vertex of the foot's collision
  hull comes within ``margin`` of the obstacle (a check in the u–z plane of
  every sample).

The planner (:mod:`hwpg_cli.planners.step_over`) may store its design in the
plan's extra datasets: ``step_over/swings`` (indices of the leading and
trailing swings) and ``step_over/foot_pitch`` (their pitch over the obstacle
[rad]); without them the swings are found from the geometry and the default
pitches are used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hwpg_cli.core.context import StageContext, is_multibody
from hwpg_cli.errors import BadInput
from hwpg_cli.feet.base import FeetTrajectories, register_foot_trajectory
from hwpg_cli.feet.polynomial import MODULATION, PolynomialFeet, quintic_blend
from hwpg_cli.language.registry import REGISTRY, Arg, parameter
from hwpg_cli.planners.obstacle import Obstacle, obstacle_from_state, time_distribution
from hwpg_cli.robot.robot_file import SoleSpec
from hwpg_cli.steps.footsteps import Footstep, StepPlan, side_name
from hwpg_cli.steps.timeline import Timeline

NAME = "step-over splines"
MARGIN_DEFAULT = 0.03  # [m] jrl-walkgen's safety boundary around the obstacle
FOOT_HEIGHT = 0.1  # [m] height of the foot above its sole when the robot has no collision geometry

parameter("stepovermargin", Arg("m", float, "m", minimum=0.0, maximum=0.5), default=(MARGIN_DEFAULT,),
          handler=NAME, help="safety distance kept between the robot's collision geometry and the obstacle")
parameter("stepoverfootpitch", Arg("leading", float, "deg", minimum=-45.0, maximum=60.0),
          Arg("trailing", float, "deg", minimum=-45.0, maximum=60.0), default=(0.0, 0.0), handler=NAME,
          help="pitch of the swing feet over the obstacle (> 0: toe down); 0 0: the leading foot flat and "
               "the trailing foot's pitch chosen by the step-over planner")
for _name in ("TimeDistributeParameters", "stepheight", "omega"):
    REGISTRY.handles(_name, NAME)


CLOSE = 0.05  # [m] a foot this close to a face moves over it only once it is above the obstacle
MAX_BUMP = 0.15  # [m] the most the swing's knots are raised to keep the foot off the obstacle


def clamped_spline(t, y):
    """A cubic spline through (t, y) with zero velocity at both ends (a clamped cubic spline)."""
    from scipy.interpolate import CubicSpline

    return CubicSpline(np.asarray(t, dtype=float), np.asarray(y, dtype=float), bc_type="clamped")


def monotone_spline(t, y):
    """The clamped cubic spline through increasing (t, y), or, where it would turn back, a C¹ monotone one.

    A C² spline through unevenly spaced knots can overshoot (the foot would move
    back toward the obstacle); then the knot velocities are Fritsch–Carlson's
    (scipy's PCHIP) with zero velocity at both ends.
    """
    from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    sp = clamped_spline(t, y)
    grid = np.linspace(t[0], t[-1], 200)
    if np.all(np.diff(sp(grid)) >= -1e-9):
        return sp
    slopes = PchipInterpolator(t, y).derivative()(t)
    slopes[0] = slopes[-1] = 0.0
    return CubicHermiteSpline(t, y, slopes)


def _hold_ends(sp, knots_t, knots_y, t):
    """``sp`` on its knot span, its end values outside."""
    return np.where(t <= knots_t[0], knots_y[0],
                    np.where(t >= knots_t[-1], knots_y[-1], sp(np.clip(t, knots_t[0], knots_t[-1]))))


@dataclass(frozen=True)
class FootProfile:
    """The foot's collision hull in its sole frame, in the x–z plane [m] (x forward, z up)."""

    x: np.ndarray
    z: np.ndarray

    @classmethod
    def from_points(cls, points: np.ndarray) -> FootProfile:
        return cls(np.asarray(points[:, 0], dtype=float), np.asarray(points[:, 2], dtype=float))

    @classmethod
    def from_sole(cls, sole: SoleSpec) -> FootProfile:
        x = np.array([sole.xmin, sole.xmax, sole.xmin, sole.xmax])
        return cls(x, np.array([0.0, 0.0, FOOT_HEIGHT, FOOT_HEIGHT]))

    @property
    def toe(self) -> float:
        """Forward-most x of the sole's bottom [m]."""
        return float(self.x[self.z < self.z.min() + 0.01].max())

    @property
    def heel(self) -> float:
        """Backward-most x of the sole's bottom [m] (negative)."""
        return float(self.x[self.z < self.z.min() + 0.01].min())

    def drop(self, pitch: np.ndarray) -> np.ndarray:
        """How far the foot's lowest point is below the sole frame at ``pitch`` [m], 0 when flat."""
        p = np.asarray(pitch)[..., None]
        low = np.max(self.x * np.sin(p) - self.z * np.cos(p), axis=-1)
        return low - float(np.max(-self.z))

    def world(self, u: np.ndarray, z: np.ndarray, pitch: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n, points) u and z of every hull vertex for sole frames at (u, z, pitch) (n,)."""
        c, s = np.cos(pitch)[:, None], np.sin(pitch)[:, None]
        return u[:, None] + self.x * c + self.z * s, z[:, None] - self.x * s + self.z * c


@dataclass(frozen=True)
class SwingShape:
    """One swing over the obstacle, in the obstacle frame, sampled at t = (k+1)·T.

    Attributes:
        u, v: along and across the crossing [m]; z: sole frame height [m]; pitch [rad].
        low: height of the foot's lowest point [m].
        clearance: smallest distance in the u–z plane between a hull vertex and the obstacle [m]
            (≥ margin, unless raising the knots by ``MAX_BUMP`` was not enough).
    """

    u: np.ndarray
    v: np.ndarray
    z: np.ndarray
    pitch: np.ndarray
    low: np.ndarray
    clearance: float


def swing_over(obstacle: Obstacle, start: tuple[float, float], target: tuple[float, float], tss: float, n: int,
               period: float, edge_times: tuple[float, float], pitches: tuple[float, float], margin: float,
               profile: FootProfile, apex: float, rise_first: bool = False) -> SwingShape:
    """Design one swing over the obstacle.

    Args:
        obstacle: the box.
        start, target: (u, v) of the sole frame before and after the swing, obstacle frame [m].
        tss: single-support time [s]; n: its samples; period: T [s].
        edge_times: (t_a, t_b) [s]: toe at the front edge, heel past the back edge.
        pitches: pitch at t_a and t_b [rad] (> 0: toe down).
        margin: distance kept from the obstacle [m].
        profile: the foot's hull.
        apex: extra height midway between t_a and t_b [m].
        rise_first: the foot rises in place until t_a, then moves (as it does anyway when it starts
            within ``CLOSE`` of the front face).
    """
    t = np.arange(1, n + 1) * period
    E = 0.5 * (1.0 - MODULATION) * tss
    ta, tb = edge_times
    pa, pb = pitches
    # pitch: 0 → pa → pb → 0 at touch-down
    pitch = clamped_spline([0.0, ta, tb, tss], [0.0, pa, pb, 0.0])(t)
    # u: toe `margin` before the front face at ta, heel `margin` past the back face at tb
    us, ut = start[0], target[0]
    ua = -margin - profile.toe * math.cos(pa)
    ub = obstacle.d + margin - profile.heel * math.cos(pb)
    if ua - us > CLOSE and not rise_first:
        knots_t, knots_u = [E, ta], [us, ua]
    else:  # the foot starts right before the face: it rises in place, then moves
        knots_t, knots_u = [ta], [us]
    if ut - ub > CLOSE:
        knots_t += [tb, tss - E]
        knots_u += [ub, ut]
    else:  # it lands right past the back face: it is over its target when its heel clears the edge
        knots_t.append(tb)
        knots_u.append(ut)
    u = _hold_ends(monotone_spline(knots_t, knots_u), knots_t, knots_u, t)
    v = start[1] + quintic_blend((t - E) / (tss - 2 * E)) * (target[1] - start[1])
    top = obstacle.top + margin + 0.005
    drop = profile.drop(pitch)
    bump = 0.0  # (the loop runs at least once: low and z are always set)
    for _ in range(10):
        za = top + bump
        low = clamped_spline([0.0, ta, 0.5 * (ta + tb), tb, tss], [0.0, za, za + apex, za, 0.0])(t)
        low = np.maximum(low, 0.0)  # a spline that dips below the ground at the ends stays on it
        z = low + drop
        deficit = _deficit(obstacle, u, z, pitch, profile, margin)
        if deficit <= 0.0 or bump >= MAX_BUMP:
            break  # (a deficit left is the planner's to find: it checks the whole robot)
        bump = min(bump + deficit + 0.003, MAX_BUMP)
    clearance = _clearance(obstacle, u, z, pitch, profile)
    return SwingShape(u, v, z, pitch, low, clearance)


def _deficit(obstacle: Obstacle, u, z, pitch, profile: FootProfile, margin: float) -> float:
    """How far [m] hull vertices dip into the obstacle grown by ``margin`` (≤ 0: none does)."""
    U, Z = profile.world(u, z, pitch)
    inside = (-margin < U) & (obstacle.d + margin > U)
    if not inside.any():
        return 0.0
    return float(np.max(np.where(inside, obstacle.top + margin - Z, -np.inf)))


def _clearance(obstacle: Obstacle, u, z, pitch, profile: FootProfile) -> float:
    U, Z = profile.world(u, z, pitch)
    du = np.maximum(np.maximum(-U, U - obstacle.d), 0.0)
    dz = np.maximum(Z - obstacle.top, 0.0)
    return float(np.min(np.hypot(du, dz)))


def crossing_swings(plan: StepPlan, obstacle: Obstacle) -> list[int]:
    """Indices of the swings whose start lies before the obstacle and whose target lies past it."""
    out = []
    for i, st in enumerate(plan.steps):
        a = obstacle.to_local([st.start.x, st.start.y, 0.0])[0]
        b = obstacle.to_local([st.target.x, st.target.y, 0.0])[0]
        if a < 0.0 and b > obstacle.d:
            out.append(i)
    return out


def default_trailing_pitch(obstacle: Obstacle, margin: float) -> float:
    """jrl-walkgen's trailing-foot pitch, 120° per metre of (height + margin), within 10…40° [rad]."""
    return math.radians(min(40.0, max(10.0, 120.0 * (obstacle.h + margin))))


@register_foot_trajectory
class StepOverFeet:
    """Clamped cubic splines over the obstacle; polynomial swings elsewhere."""

    name = NAME
    APEX = (0.04, 0.01)  # [m] extra height midway over the obstacle: leading, trailing (jrl-walkgen)

    def __init__(self, base: PolynomialFeet, obstacle: Obstacle, factors: tuple[float, ...], margin: float,
                 profiles: dict[str, FootProfile] | None, pitches: tuple[float, float]):
        """
        Args:
            base: the polynomial feet of the other swings.
            obstacle: the box.
            factors: ``:TimeDistributeParameters``.
            margin: ``:stepovermargin`` [m].
            profiles: the feet's collision hulls by side (None, for a point-mass robot: the sole
                rectangle, 0.1 m high).
            pitches: ``:stepoverfootpitch`` [rad] (leading, trailing; a 0 trailing pitch: the default).
        """
        self.base = base
        self.obstacle = obstacle
        self.factors = factors
        self.margin = margin
        self.profiles = profiles
        self.pitches = pitches

    @classmethod
    def from_context(cls, ctx: StageContext) -> StepOverFeet:
        state = ctx.state
        robot = ctx.robot
        profiles = None
        if is_multibody(robot):
            from hwpg_cli.planners.collision import foot_points

            try:
                profiles = {s: FootProfile.from_points(foot_points(robot, s)) for s in ("left", "right")}
            except (ValueError, RuntimeError, OSError) as exc:
                why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                raise BadInput(f"stepping over an obstacle needs the feet's collision geometry, which cannot be "
                               f"loaded from {robot.spec.urdf} ({why})") from None
            empty = [s for s, p in profiles.items() if p.x.size == 0]
            if empty:
                raise BadInput(f"stepping over an obstacle needs the feet's collision geometry: {robot.spec.urdf} "
                               f"has none on the last two joints of the {' and '.join(empty)} leg")
        pitch = state.values.get("stepoverfootpitch", (0.0, 0.0))
        return cls(PolynomialFeet(ctx.params.step_height, ctx.params.omega), obstacle_from_state(state),
                   time_distribution(state), float(state.values.get("stepovermargin", MARGIN_DEFAULT)), profiles,
                   (math.radians(pitch[0]), math.radians(pitch[1])))

    def profile(self, side: str, sole: SoleSpec) -> FootProfile:
        return self.profiles[side] if self.profiles else FootProfile.from_sole(sole)

    def swing_pitches(self, plan: StepPlan) -> tuple[float, float]:
        """Pitch of the leading and trailing feet over the obstacle [rad]: the planner's, else the script's."""
        if plan.step_over is not None:
            return plan.step_over.foot_pitch
        lead, trail = self.pitches
        return lead, trail if trail != 0.0 else default_trailing_pitch(self.obstacle, self.margin)

    def step_over_swings(self, plan: StepPlan) -> list[int]:
        """The leading and trailing swings: the planner's, else the first two that cross the obstacle."""
        if plan.step_over is not None:
            return [plan.step_over.lead, plan.step_over.trail]
        return crossing_swings(plan, self.obstacle)[:2]

    def shape(self, st: Footstep, n: int, period: float, role: int, pitch: float, sole: SoleSpec) -> SwingShape:
        """The spline swing of step ``st`` (role 0: leading, 1: trailing)."""
        ob = self.obstacle
        a = ob.to_local([st.start.x, st.start.y, 0.0])
        b = ob.to_local([st.target.x, st.target.y, 0.0])
        f = self.factors[2 * role: 2 * role + 2]
        return swing_over(ob, (a[0], a[1]), (b[0], b[1]), st.tss, n, period,
                          (f[0] * st.tss / 5.0, f[1] * st.tss / 5.0), (pitch, pitch), self.margin,
                          self.profile(side_name(st.side), sole), self.APEX[role], rise_first=(role == 1))

    def generate(self, plan: StepPlan, timeline: Timeline, sole: SoleSpec) -> FeetTrajectories:
        base = self.base.generate(plan, timeline, sole)
        pitches = self.swing_pitches(plan)
        R = self.obstacle.rotation[:2, :2]
        origin = np.array([self.obstacle.x, self.obstacle.y])
        out = {s: (base.side(s).position.copy(), base.side(s).pitch.copy()) for s in ("left", "right")}
        for role, i in enumerate(self.step_over_swings(plan)):
            st, ph = plan.steps[i], timeline.swings[i]
            sh = self.shape(st, ph.n_ss, timeline.period, role, pitches[role], sole)
            position, pitch = out[side_name(st.side)]
            sl = slice(ph.ss, ph.end)
            position[sl, :2] = origin + np.column_stack((sh.u, sh.v)) @ R.T
            position[sl, 2] = sh.z
            pitch[sl] = sh.pitch
        left, right = (replace(base.side(s), position=out[s][0], pitch=out[s][1]) for s in ("left", "right"))
        return FeetTrajectories(left, right)
