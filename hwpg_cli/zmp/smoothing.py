"""jrl-walkgen's smoothing of the ZMP reference (ZMPDiscretization::FilterOutValues).

A normalised sin² window of ⌊0.05/T⌋ + 1 taps (11 at 5 ms) with a two-sample
look-ahead is applied chunk by chunk (initial standing, each step, the end).
Where the window reaches before the start of a chunk it reads the *already
smoothed* output, not the raw reference: that recursion is what makes the
result match jrl-walkgen's to 0.1 µm, where a plain convolution of the whole
signal is 1.2 mm off at worst.
"""

from __future__ import annotations

import math

import numpy as np

LOOKAHEAD = 2


def sin2_window(period: float) -> np.ndarray:
    """The normalised window, ``w_j ∝ sin²(π j / n)``, j = 0 … n, n = ⌊0.05 / T⌋."""
    n = int(math.floor(0.05 / period + 1e-9))
    w = np.sin(np.pi * np.arange(n + 1) / n) ** 2
    return w / w.sum()


class ChunkSmoother:
    """Smooths consecutive chunks of a reference, keeping the smoothed history.

    Args:
        period: sampling period T [s].
        capacity: total number of samples that will be pushed.
        dim: values per sample.
    """

    def __init__(self, period: float, capacity: int, dim: int = 2):
        self.w = sin2_window(period)
        self.out = np.empty((capacity, dim))
        self.size = 0

    @property
    def last(self) -> np.ndarray:
        return self.out[self.size - 1]

    def push(self, raw: np.ndarray, initial: bool = False) -> None:
        """Smooth one chunk ``raw`` (n × dim) and append it to the output."""
        w, n, s0 = self.w, raw.shape[0], self.size
        taps = w.shape[0]
        # The first samples of the chunk may read before it: one by one.
        head = min(n, taps - 1 - LOOKAHEAD + 1)
        out = self.out
        for i in range(head):
            acc = np.zeros(raw.shape[1])
            o = s0 + i - 1 - LOOKAHEAD  # jrl-walkgen's index into the smoothed history
            for j in range(taps):
                r = i - j + LOOKAHEAD
                if r >= 0:
                    v = raw[min(r, n - 1)]
                elif initial:
                    v = raw[min(LOOKAHEAD, n - 1)]
                elif -r < o:
                    v = out[o + r]
                else:
                    v = out[0]
                acc += w[j] * v
            out[s0 + i] = acc
        if n > head:
            # Past the head the window sees only this chunk (clamped at its end): a convolution.
            padded = np.concatenate((raw, np.repeat(raw[-1:], LOOKAHEAD, axis=0)))
            for d in range(raw.shape[1]):
                full = np.convolve(padded[:, d], w)
                out[s0 + head:s0 + n, d] = full[head + LOOKAHEAD:n + LOOKAHEAD]
        self.size = s0 + n
