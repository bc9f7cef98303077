"""Kajita's ZMP heuristic (jrl-walkgen's ZMPDiscretization).

The ZMP stands at its start point for the initial 2·N_L samples; for each swing
it passes, around the double support, to the support foot's point of the ZMP
chain and stays there through the single support; at the end it moves to the
midpoint of the last two supports. How it passes is ``:zmpsmoothing``
(:mod:`hwpg_cli.zmp.transfer`): by default a smooth transfer that stays in the
support polygon; ``jrl-walkgen``: jrl-walkgen's linear ramp over the double
support, smoothed chunk by chunk (:mod:`hwpg_cli.zmp.smoothing`). The yaw turns
with a cubic during each single support toward the landing foot's yaw.
"""

from __future__ import annotations

import numpy as np

from hwpg_cli.core.context import StageContext
from hwpg_cli.language.registry import REGISTRY
from hwpg_cli.robot.robot_file import SoleSpec
from hwpg_cli.steps.footsteps import StepPlan
from hwpg_cli.steps.timeline import Timeline
from hwpg_cli.zmp.base import ZmpReference, register_zmp_reference
from hwpg_cli.zmp.smoothing import ChunkSmoother
from hwpg_cli.zmp.transfer import COMMAND, JRL, MARGIN, SPREAD, Poses, join_transfers, spreads, zmp_smoothing


def cubic_blend(s: np.ndarray) -> np.ndarray:
    """3s² − 2s³ on s clipped to [0, 1]: zero velocity at both ends."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def start_standing(sm: ChunkSmoother, plan: StepPlan, timeline: Timeline, yaw: np.ndarray) -> float:
    """Push the initial standing (the ZMP on its start point) into ``sm``; the yaw there; return it [rad]."""
    start = np.array([plan.zmp_start.x, plan.zmp_start.y])
    sm.push(np.repeat(start[None, :], timeline.start, axis=0), initial=True)
    yaw[: timeline.start] = plan.zmp_start.yaw
    return plan.zmp_start.yaw


def swing_yaw(yaw: np.ndarray, ph, st, period: float, th: float) -> float:
    """Fill the yaw of one step's double and single support; return the yaw at its end [rad]."""
    yaw[ph.ds:ph.ss] = th
    # jrl-walkgen evaluates the cubic at k·T, k = 0 … n−1 (it ends just short of the target).
    s = np.arange(ph.n_ss) * period / st.tss
    yaw[ph.ss:ph.end] = th + cubic_blend(s) * (st.target.yaw - th)
    return float(yaw[ph.end - 1])


def walk_yaw(plan: StepPlan, timeline: Timeline) -> np.ndarray:
    """(N,) yaw of the ZMP frame [rad]: the start's, then each swing's (:func:`swing_yaw`), then held."""
    yaw = np.empty(timeline.total)
    yaw[: timeline.start] = th = plan.zmp_start.yaw
    for st, ph in zip(plan.steps, timeline.swings):
        th = swing_yaw(yaw, ph, st, timeline.period, th)
    yaw[timeline.end_move:] = th
    return yaw


def end_standing(sm: ChunkSmoother, timeline: Timeline, yaw: np.ndarray, th: float, mid: np.ndarray) -> None:
    """Push the end phase: a linear move to ``mid`` (the feet's midpoint), then standing there."""
    z0 = sm.last.copy()
    n_move = timeline.end_hold - timeline.end_move
    k = np.arange(1, n_move + 1)[:, None]
    move = z0 + k * (mid - z0) / n_move
    hold = np.repeat(mid[None, :], timeline.total - timeline.end_hold, axis=0)
    sm.push(np.concatenate((move, hold)))
    yaw[timeline.end_move:] = th


@register_zmp_reference
class KajitaZmpReference:
    """The heuristic ZMP reference: the centre of the support foot, smoothed transfers."""

    name = "Kajita heuristic"

    def __init__(self, smoothing: str, sole: SoleSpec | None, margin: float, spread: float):
        """
        Args:
            smoothing: ``:zmpsmoothing`` (:mod:`hwpg_cli.zmp.transfer`).
            sole: the sole rectangle (robot file), None if it has none.
            margin: ``:zmpmargin`` [m]; spread: the longest reach of a transfer into a single support [s].
        """
        self.smoothing = smoothing
        self.sole = sole
        self.margin = margin
        self.spread = spread

    @classmethod
    def from_context(cls, ctx: StageContext) -> KajitaZmpReference:
        v = ctx.state.values
        return cls(zmp_smoothing(ctx.state, ctx.robot.spec), ctx.robot.spec.sole, float(v[MARGIN]), SPREAD)

    def generate(self, plan: StepPlan, timeline: Timeline) -> ZmpReference:
        if self.smoothing != JRL:
            return ZmpReference(xy=self.transfers(plan, timeline), yaw=walk_yaw(plan, timeline))
        T = timeline.period
        sm = ChunkSmoother(T, timeline.total)
        yaw = np.empty(timeline.total)
        th = start_standing(sm, plan, timeline, yaw)
        for st, ph in zip(plan.steps, timeline.swings):
            z0 = sm.last.copy()
            target = np.array([st.zmp_support.x, st.zmp_support.y])
            k = np.arange(ph.n_ds)[:, None]
            ramp = z0 + k * (target - z0) / ph.n_ds
            hold = np.repeat(target[None, :], ph.n_ss, axis=0)
            sm.push(np.concatenate((ramp, hold)))
            th = swing_yaw(yaw, ph, st, T, th)
        last = plan.steps[-1]
        mid = 0.5 * np.array([last.zmp_support.x + last.zmp_target.x, last.zmp_support.y + last.zmp_target.y])
        end_standing(sm, timeline, yaw, th, mid)
        return ZmpReference(xy=sm.out, yaw=yaw)

    def transfers(self, plan: StepPlan, timeline: Timeline) -> np.ndarray:
        """(N, 2) the ``support`` reference: the support points joined by transfers (:func:`spreads`) [m]."""
        start = np.array([plan.zmp_start.x, plan.zmp_start.y])
        last = plan.steps[-1]
        mid = 0.5 * np.array([last.zmp_support.x + last.zmp_target.x, last.zmp_support.y + last.zmp_target.y])
        points = np.array([start] + [(st.zmp_support.x, st.zmp_support.y) for st in plan.steps] + [mid])
        a_max = int(round(self.spread / timeline.period))
        supports = [st.support for st in plan.steps]
        n_ss = [ph.n_ss for ph in timeline.swings]
        # transfer i: points[i] -> points[i + 1]; the last one, to the feet's midpoint, ends standing
        n_move = timeline.end_hold - timeline.end_move
        n_ds = np.array([ph.n_ds for ph in timeline.swings] + [n_move])
        room = np.minimum(a_max, [timeline.start] + [n // 2 for n in n_ss])  # before each transfer
        after = np.array([n // 2 for n in n_ss] + [timeline.total - timeline.end_hold])  # after it
        reach = self.reach(points[:-1], points[1:], Poses.of([None] + supports), Poses.of(supports + [None]),
                           n_ds, np.minimum(room, after))
        first = [ph.ds for ph in timeline.swings] + [timeline.end_move]
        moves = [(k0 - a, n + 2 * a, d) for k0, n, a, d in zip(first, n_ds.tolist(), reach.tolist(),
                                                                np.diff(points, axis=0))]
        return join_transfers(start, timeline.total, moves)

    def reach(self, z0: np.ndarray, z1: np.ndarray, old: Poses, new: Poses, n_ds: np.ndarray,
              a_max: np.ndarray) -> np.ndarray:
        """Samples each transfer from ``z0`` to ``z1`` [m] reaches into each single support (:func:`spreads`)."""
        if self.sole is None:
            return np.ones(len(n_ds), int)
        return spreads(z0, z1, old, new, self.sole, self.margin, n_ds, a_max)


for _name in ("singlesupporttime", "doublesupporttime", COMMAND, MARGIN):
    REGISTRY.handles(_name, KajitaZmpReference.name)
