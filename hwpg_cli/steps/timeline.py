"""The sample timeline of a walk, shared by the ZMP reference and the feet.

jrl-walkgen's ZMPDiscretization: an initial standing phase of 2·N_L samples,
then per swing a double support of round(Tds/T) samples followed by a single
support of round(Tss/T) samples, then an end phase of round(Tds/2T) samples
(the ZMP moves to the midpoint of the last two supports) and 3·N_L samples of
standing. The controller emits N − 2·N_L rows: the last samples are only
previewed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hwpg_cli.steps.footsteps import StepPlan


def samples(duration: float, period: float) -> int:
    """round(duration / period), the way jrl-walkgen counts samples."""
    return int(round(duration / period))


@dataclass(frozen=True)
class SwingPhases:
    """Sample ranges of one swing: double support [ds, ss), single support [ss, end)."""

    ds: int
    ss: int
    end: int

    @property
    def n_ds(self) -> int:
        return self.ss - self.ds

    @property
    def n_ss(self) -> int:
        return self.end - self.ss


@dataclass(frozen=True)
class Timeline:
    """Sample layout of a walk.

    Attributes:
        period: T [s].
        preview: N_L, preview window in samples.
        swings: phases of each swing.
        end_move: first sample of the end phase (ZMP to the midpoint).
        end_hold: first sample of the final standing.
        total: number of samples of the ZMP reference (N).
        rows: number of output rows (N − 2·N_L).
    """

    period: float
    preview: int
    swings: tuple[SwingPhases, ...]
    end_move: int
    end_hold: int
    total: int

    @property
    def rows(self) -> int:
        return self.total - 2 * self.preview

    @property
    def start(self) -> int:
        return 2 * self.preview


def build_timeline(plan: StepPlan, period: float, preview_time: float, tds_end: float) -> Timeline:
    """Lay out the samples of ``plan``.

    Args:
        period: sampling period T [s].
        preview_time: preview window [s].
        tds_end: double-support time that sizes the end move [s].
    """
    nl = samples(preview_time, period)
    k = 2 * nl
    swings = []
    for st in plan.steps:
        n1, n2 = samples(st.tds, period), samples(st.tss, period)
        swings.append(SwingPhases(k, k + n1, k + n1 + n2))
        k += n1 + n2
    end_move = k
    end_hold = k + max(1, samples(tds_end / 2, period))
    total = end_hold + int(math.floor(3 * preview_time / period + 1e-9))
    return Timeline(period, nl, tuple(swings), end_move, end_hold, total)
