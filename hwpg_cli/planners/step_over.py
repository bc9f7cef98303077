"""Walk mode 2: stepping over an obstacle (paper section 6.2, jrl-walkgen's StepOverPlanner).

From the obstacle (``:obstacleparameters``) and the robot, the planner chooses
the footholds before and after the obstacle and the CoM height, then the walk
is planned as any other, with the step-over swings
(:mod:`hwpg_cli.feet.step_over`) and upper body (:mod:`hwpg_cli.posture.step_over`).

Footholds. The robot walks straight along x (its initial heading, which the
obstacle's front face must cross at right angles: theta = 0). The double
support over the obstacle straddles it with a step of length L: the front
foot's heel (the foot's collision hull) lands ``:stepovermargin`` + 1 cm past
the back face and the rear foot takes the rest (its toe at least as far before
the front face): the trailing leg needs the room. Steps of at most the script's
step length (the longest forward x of its :stepseq, 0.2 m if none) bring the
rear foot there, the other foot swings over (leading), the rear foot follows
(trailing) and lands one step beyond, then one step of each foot and a last
one side by side end the walk. The script's steps are overridden: only the
sign of the first step's y (which foot supports first) and the step length
are read from them; the feet keep the robot's own spacing. The two swings over
the obstacle and their neighbours take ``:stepovertiming`` (jrl-walkgen: 1.5 s
single support, 0.04 s double support); the other steps the script's timing.

Search. For each CoM height from the script's (``:comheight``, else the
reference pose's) down by 2 cm (at most 8 heights), each step length from the
shortest straddle up by 2 cm (at most 10 lengths): build the footholds, run
the ZMP reference, the feet and stage 1 of the algorithm at that height (the
preview control is re-run at every height) and realize the posture; the first
candidate that passes every criterion is kept:

1. leg IK: every foot pose of the whole walk is within reach and every moved
   joint within its limits at that waist height;
2. knee: both knees stay bent by at least ``:stepoverkneemin`` (jrl-walkgen's
   15°) over the whole walk;
3. obstacle: no collision geometry of the robot comes within ``:stepovermargin``
   of the obstacle from the step before the obstacle to the step after it
   (pinocchio + coal, :mod:`hwpg_cli.planners.collision`);
4. self-collision: no two leg collision hulls that the SRDF does not exempt come
   within 5 mm during the two swings over the obstacle.

A foot out of reach or a straight knee ends the lengths of a height (a longer
step only stretches the legs more). If no candidate passes, the plan is
rejected (exit 3) with the criterion that failed, at which CoM height and step
length, for the closest candidate and for each height. The walk's CoM height
is the chosen one from start to end (``StepPlan.com_height``).
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, replace

import numpy as np

from hwpg_cli.core import stages
from hwpg_cli.core.algorithms import ALGORITHMS
from hwpg_cli.core.context import StageContext, is_multibody
from hwpg_cli.core.stages import References
from hwpg_cli.errors import BadInput, OutOfReach, PlanRejected
from hwpg_cli.feet.step_over import MARGIN_DEFAULT, FootProfile, default_trailing_pitch
from hwpg_cli.feet.step_over import NAME as FEET_NAME
from hwpg_cli.language.registry import REGISTRY, Arg, parameter
from hwpg_cli.planners.obstacle import HANDLER, obstacle_datasets, obstacle_from_state
from hwpg_cli.posture.step_over import NAME as POSTURE_NAME
from hwpg_cli.steps.base import register_step_planner
from hwpg_cli.steps.footsteps import LEFT, RIGHT, RelativeStep, StepOverDesign, StepPlan
from hwpg_cli.steps.step_stack import build_step_plan, relative_steps

parameter("stepovertiming", Arg("tss", float, "s", positive=True, maximum=60.0),
          Arg("tds", float, "s", positive=True, maximum=60.0), default=(1.5, 0.04), handler=HANDLER,
          help="single- and double-support times of the two swings over the obstacle and of the steps before "
               "and after them")
parameter("stepoverkneemin", Arg("angle", float, "deg", minimum=0.0, maximum=90.0), default=(15.0,),
          handler=HANDLER, help="smallest knee bend the step-over planner accepts anywhere in the walk")
for _name in ("stepovermargin", "stepoverwaistyaw", "stepoverfootpitch", "TimeDistributeParameters",
              "singlesupporttime", "doublesupporttime", "comheight"):
    REGISTRY.handles(_name, HANDLER)

HEIGHT_STEP, HEIGHTS = 0.02, 8  # [m], count: CoM heights tried
LENGTH_STEP, LENGTHS = 0.02, 10  # [m], count: step lengths tried
SELF_COLLISION_MIN = 0.005  # [m] between two leg hulls
DEFAULT_STEP = 0.2  # [m] jrl-walkgen's nominal step length
FOOT_ROOM = 0.01  # [m] between the feet and the obstacle, beyond the margin

CRITERIA = ("leg IK", "knee", "obstacle", "self-collision")  # in the order they are checked


@dataclass(frozen=True)
class Verdict:
    """The outcome of one candidate.

    Attributes:
        com_height, step_length: the candidate [m].
        failed: index in :data:`CRITERIA` of the first criterion that failed, or None.
        detail: what failed, with the amount (or the clearance reached).
        slack: how far the failing quantity was from passing (the larger, the closer) [m or rad].
        clearance: smallest robot–obstacle distance [m] when measured.
        stretched: a foot was out of reach or a knee too straight.
    """

    com_height: float
    step_length: float
    failed: int | None
    detail: str
    slack: float = -math.inf
    clearance: float = math.nan
    stretched: bool = False

    @property
    def ok(self) -> bool:
        return self.failed is None

    def rank(self) -> tuple:
        return (len(CRITERIA) if self.failed is None else self.failed, self.slack)

    def failure(self) -> str:
        """The criterion that failed, or "passes"."""
        return "passes" if self.failed is None else CRITERIA[self.failed]

    def describe(self) -> str:
        what = "passes" if self.failed is None else f"{CRITERIA[self.failed]}: {self.detail}"
        return f"CoM height {self.com_height:.3f} m, step length {self.step_length:.3f} m: {what}"


@dataclass(frozen=True)
class Layout:
    """Footholds of one step length.

    Attributes:
        plan: the footsteps.
        lead, trail: indices of the swings over the obstacle.
        window: (first, end) swing indices whose samples are checked for collisions.
    """

    plan: StepPlan
    lead: int
    trail: int
    window: tuple[int, int]


@register_step_planner(2)
class StepOverPlanner:
    """Footholds and CoM height that step over the obstacle (walk mode 2)."""

    name = HANDLER
    feet = FEET_NAME
    posture = POSTURE_NAME

    def __init__(self, ctx):
        self.ctx = ctx
        state = ctx.state
        if not is_multibody(ctx.robot):
            raise BadInput(f"walk mode 2 (stepping over an obstacle) needs a multibody robot with collision "
                           f"geometry; {ctx.robot.spec.name} is a point mass (expected e.g. --robot talos)")
        self.obstacle = obstacle_from_state(state)
        heading = ctx.left0.yaw
        if abs(math.remainder(self.obstacle.theta - heading, 2 * math.pi)) > 1e-9:
            raise state.error("obstacleparameters",
                              f":obstacleparameters theta {math.degrees(self.obstacle.theta):g} deg: the "
                              f"step-over planner walks straight along the robot's heading "
                              f"({math.degrees(heading):g} deg), which must cross the obstacle at right angles "
                              f"(expected theta {math.degrees(heading):g})")
        v = state.values
        self.margin = float(v.get("stepovermargin", MARGIN_DEFAULT))
        self.knee_min = math.radians(float(v.get("stepoverkneemin", 15.0)))
        self.tss_over, self.tds_over = (float(x) for x in v.get("stepovertiming", (1.5, 0.04)))
        T = ctx.params.period
        for name, value in (("tss", self.tss_over), ("tds", self.tds_over)):
            n = value / T
            if abs(n - round(n)) > 1e-6 or round(n) < 1:
                raise state.error("stepovertiming", f":stepovertiming {name} {value:g} is not a multiple of the "
                                                    f"sampling period {T:g} s (expected a whole number of periods)")
        rel = relative_steps(state, ctx.half_spacing)
        self.first_support = RIGHT if rel[0].y < 0 else LEFT
        forward = [s.x for s in rel[1:] if s.x > 0.0]
        self.step = min(max(forward), 0.4) if forward and max(forward) >= 0.05 else DEFAULT_STEP
        self.loc = rel[0].loc
        from hwpg_cli.planners.collision import foot_points

        pts = np.vstack([foot_points(ctx.robot, s) for s in ("left", "right")])
        prof = FootProfile.from_points(pts) if pts.size else None
        sole = ctx.robot.spec.sole
        self.toe = prof.toe if prof else sole.xmax
        self.heel = prof.heel if prof else sole.xmin
        self.pitches = (math.radians(v.get("stepoverfootpitch", (0.0, 0.0))[0]),
                        math.radians(v.get("stepoverfootpitch", (0.0, 0.0))[1])
                        or default_trailing_pitch(self.obstacle, self.margin))
        self.verdicts: list[Verdict] = []
        self.seconds = 0.0
        self._distance = None
        self._walks: dict[int, tuple[StepPlan, References]] = {}
        self.algorithm = ALGORITHMS[ctx.params.algorithm]
        self._layouts: dict = {}

    @classmethod
    def from_context(cls, ctx: StageContext) -> StepOverPlanner:
        return cls(ctx)

    # -- footholds ------------------------------------------------------------------------------
    @property
    def shortest_step(self) -> float:
        """The shortest straddle [m]: depth, foot length and the margin plus 1 cm on both sides.

        (The extra centimetre is room for the toe of the rear foot, which moves forward
        a few millimetres when the foot turns about it.)
        """
        return self.obstacle.d + (self.toe - self.heel) + 2 * (self.margin + FOOT_ROOM)

    def layout(self, L: float) -> Layout | None:
        """Footholds for a straddle of length ``L`` [m]: the front foot lands right past the obstacle.

        The front foot's heel stands ``margin`` + 1 cm past the back face, the rear foot
        takes the rest of the step: the trailing leg, whose shank passes over the front
        edge just after it lifts off, needs the room (on Talos a centred straddle needs
        4–8 cm more step for the same clearance). None if the rear foot would have to
        stand less than 2 cm ahead of where the feet start.
        """
        ctx, ob = self.ctx, self.obstacle
        p = ctx.params
        gap = L - ob.d - (self.toe - self.heel) - (self.margin + FOOT_ROOM)
        x_rear = ob.x - gap - self.toe
        x0 = max(ctx.left0.x, ctx.right0.x)
        room = x_rear - x0
        if room < 0.02:
            return None
        n = max(1, math.ceil(room / self.step - 1e-9))
        s = room / n
        w = 2 * ctx.half_spacing
        side = self.first_support  # the support foot; the other one swings
        rel = [RelativeStep(0.0, side * ctx.half_spacing, 0.0, self.loc)]
        normal = (p.tss, p.tds)
        over = (self.tss_over, self.tds_over)
        # approach (the last one, "before", slow), leading over, trailing over, after, one more, side by side
        moves = [(s, normal)] * (n - 1) + [(s, over), (L, over), (self.step, over), (self.step, over),
                                           (self.step, normal), (0.0, normal)]
        for x, (tss, tds) in moves:
            side = -side
            rel.append(RelativeStep(x, side * w, 0.0, self.loc, tss, tds))
        plan = build_step_plan(rel, ctx.left0, ctx.right0, p.tss, p.tds, ctx.zmp_origin)
        return Layout(plan, lead=n, trail=n + 1, window=(n - 1, n + 3))

    # -- one candidate --------------------------------------------------------------------------
    def _strategies(self):
        """The feet, posture and obstacle-distance objects (independent of the candidate), built once."""
        if self._distance is None:
            from hwpg_cli.feet.base import FOOT_TRAJECTORIES
            from hwpg_cli.planners.collision import ObstacleDistance
            from hwpg_cli.posture.base import POSTURE_REALIZERS

            self._feet = FOOT_TRAJECTORIES[FEET_NAME].from_context(self.ctx)
            self._realizer = POSTURE_REALIZERS[POSTURE_NAME].from_context(self.ctx)
            try:
                self._distance = ObstacleDistance(self.ctx.robot, self.obstacle)
            except (ValueError, RuntimeError, OSError) as exc:
                why = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
                raise BadInput(f"walk mode 2 needs the robot's collision geometry, which cannot be loaded from "
                               f"{self.ctx.robot.spec.urdf} ({why})") from None
        return self._feet, self._realizer, self._distance

    def _walk(self, lay: Layout) -> tuple[StepPlan, References]:
        """The plan of a layout and its ZMP reference and feet (they do not depend on the CoM height), cached."""
        key = id(lay)  # layouts are cached per step length, so their ids are stable
        if key not in self._walks:
            plan = replace(lay.plan, step_over=self.design(lay), extra=self.design_datasets(lay))
            steps = stages.steps_of(self.ctx, self.algorithm, plan, FEET_NAME, POSTURE_NAME)
            self._walks[key] = (plan, stages.references(steps, self.algorithm, feet_generator=self._strategies()[0]))
        return self._walks[key]

    def evaluate(self, lay: Layout, zc: float, L: float) -> tuple[Verdict, np.ndarray | None]:
        """Stage 1 of the walk at CoM height ``zc`` and the four criteria: (verdict, realized q or None)."""
        from hwpg_cli.planners.collision import self_collision

        ctx = replace(self.ctx, com0=np.array([self.ctx.com0[0], self.ctx.com0[1], zc]))
        robot = ctx.robot
        assert is_multibody(robot)  # (the constructor refuses a point mass)
        plan, refs = self._walk(lay)
        steps = stages.steps_of(ctx, self.algorithm, plan, FEET_NAME, POSTURE_NAME)
        tl, time, rows = steps.timeline, steps.time, steps.timeline.rows
        _, realizer, distance = self._strategies()
        s1 = stages.stage1(steps, self.algorithm, refs)
        try:
            q = stages.realization(steps, s1.com, s1.feet, realizer).q
        except PlanRejected as exc:  # a foot beyond its leg, or a joint limit
            return Verdict(zc, L, 0, str(exc), stretched=isinstance(exc, OutOfReach)), None
        # knee bend over the whole walk
        bend = np.full(rows, np.inf)
        for side in ("left", "right"):
            sign = realizer.legs[side].signs[3] if side in realizer.legs else 1.0
            bend = np.minimum(bend, q[:, robot.legs[side].q_idx[3]] * sign)
        k = int(np.argmin(bend))
        if bend[k] < self.knee_min:
            return Verdict(zc, L, 1, f"a knee straightens to {math.degrees(bend[k]):.1f} deg at t = {time[k]:.2f} s "
                                     f"(expected at least {math.degrees(self.knee_min):g} deg, :stepoverkneemin)",
                           slack=float(bend[k] - self.knee_min), stretched=True), None
        a, b = tl.swings[lay.window[0]].ds, min(tl.swings[lay.window[1] - 1].end, rows)
        qw = q[a:b]
        kw, dist, geom = distance.distances(qw).worst()
        if dist < self.margin:
            what = "touches" if dist <= 0 else f"comes within {dist * 1e3:.1f} mm of"
            return Verdict(zc, L, 2, f"{geom} {what} the obstacle at t = {time[a + kw]:.2f} s (expected at least "
                                     f"{self.margin * 1e3:g} mm, :stepovermargin)",
                           slack=dist - self.margin, clearance=dist), None
        c, e = tl.swings[lay.lead].ss, min(tl.swings[lay.trail].end, rows)  # the two swings over it
        d_self, ks, pair = self_collision(robot, q[c:e])
        if d_self < SELF_COLLISION_MIN:
            return Verdict(zc, L, 3, f"{pair} come within {d_self * 1e3:.1f} mm at t = {time[c + ks]:.2f} s "
                                     f"(expected at least {SELF_COLLISION_MIN * 1e3:g} mm)",
                           slack=d_self - SELF_COLLISION_MIN, clearance=dist), None
        return Verdict(zc, L, None, f"clearance {dist * 1e3:.1f} mm ({geom} at t = {time[a + kw]:.2f} s)",
                       clearance=dist), q

    def design(self, lay: Layout) -> StepOverDesign:
        """What the later stages read from the planner: the swings over the obstacle and the feet's pitch."""
        return StepOverDesign(lay.lead, lay.trail, self.pitches)

    def design_datasets(self, lay: Layout) -> dict:
        return {"step_over/swings": (np.array([[lay.lead, lay.trail]]), "", ""),
                "step_over/foot_pitch": (np.array([self.pitches]), "rad", "sole")}

    # -- the search -----------------------------------------------------------------------------
    def heights(self) -> list[float]:
        top = float(self.ctx.com0[2])
        return [top - i * HEIGHT_STEP for i in range(HEIGHTS)]

    def lengths(self) -> list[float]:
        first = math.ceil(self.shortest_step * 100 - 1e-6) / 100
        return [first + i * LENGTH_STEP for i in range(LENGTHS)]

    def build(self, ctx) -> StepPlan:
        t0 = _time.perf_counter()
        chosen = None
        if self.layout(self.lengths()[0]) is None:
            ob, L = self.obstacle, self.lengths()[0]
            x_rear = ob.x - (L - ob.d - (self.toe - self.heel) - (self.margin + FOOT_ROOM)) - self.toe
            raise PlanRejected(
                f"cannot step over the {ob.describe()}: it is too close to the robot or behind it (the rear foot "
                f"would have to stand at x = {x_rear:.3f} m to straddle it with the shortest step, {L:.3f} m, "
                f"while the feet start at x = {max(self.ctx.left0.x, self.ctx.right0.x):.3f} m; expected it at "
                f"least 2 cm ahead of them: move the obstacle farther)")
        for zc in self.heights():
            for L in self.lengths():
                key = round(L, 6)
                if key not in self._layouts:
                    self._layouts[key] = self.layout(L)
                lay = self._layouts[key]
                if lay is None:  # a longer step would put the rear foot behind the start
                    break
                v, _ = self.evaluate(lay, zc, L)
                self.verdicts.append(v)
                if v.ok:
                    chosen = (lay, v)
                    break
                if v.stretched:  # a longer step only stretches the legs more
                    break
            if chosen:
                break
        self.seconds = _time.perf_counter() - t0
        if chosen is None:
            raise PlanRejected(self.rejection())
        lay, v = chosen
        extra = {**obstacle_datasets(self.obstacle), **self.design_datasets(lay),
                 "step_over/step_length": (np.array([v.step_length]), "m", ""),
                 "step_over/com_height": (np.array([v.com_height]), "m", "world"),
                 "step_over/clearance": (np.array([v.clearance]), "m", "world"),
                 "step_over/margin": (np.array([self.margin]), "m", ""),
                 "step_over/search": (self.search_table(), "m, m, ", "")}
        return replace(lay.plan, com_height=v.com_height, step_over=self.design(lay), extra=extra)

    def search_table(self) -> np.ndarray:
        """(candidates, 3): CoM height [m], step length [m], criterion code (0 passed, 1 + index in CRITERIA)."""
        return np.array([[v.com_height, v.step_length, 0 if v.failed is None else 1 + v.failed] for v in self.verdicts])

    def rejection(self) -> str:
        ob = self.obstacle
        best = max(self.verdicts, key=Verdict.rank)
        per_height: dict[float, Verdict] = {}
        for v in self.verdicts:
            if v.com_height not in per_height or v.rank() > per_height[v.com_height].rank():
                per_height[v.com_height] = v
        heights = sorted(per_height, reverse=True)
        summary = "; ".join(f"{z:.3f} m: {per_height[z].failure()} (step {per_height[z].step_length:.3f} m)"
                            for z in heights)
        return (f"cannot step over the {ob.describe()}: no candidate passes (CoM height {heights[0]:.3f}…"
                f"{heights[-1]:.3f} m, step length {self.lengths()[0]:.3f}…{self.lengths()[-1]:.3f} m, margin "
                f"{self.margin * 1e3:g} mm); closest: {best.describe()}; at each CoM height, the candidate that got "
                f"furthest failed on: {summary}")

