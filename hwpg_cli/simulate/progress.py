"""A progress bar on stderr, drawn only when stderr is a terminal."""

from __future__ import annotations

import sys
import time
from typing import TextIO

WIDTH = 30
MIN_INTERVAL = 0.1  # [s] between redraws


class ProgressBar:
    """``progress(fraction)`` redraws the bar; :meth:`close` ends the line.

    Args:
        label: text before the bar.
        total: simulated seconds the bar stands for (shown as a count).
        enabled: draw at all (False with ``-q`` or when stderr is not a TTY).
    """

    def __init__(self, label: str, total: float, enabled: bool, stream: TextIO | None = None):
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.label, self.total = label, total
        self.t0 = time.perf_counter()
        self.last = 0.0
        self.drawn = False

    @classmethod
    def for_terminal(cls, label: str, total: float, quiet: bool) -> ProgressBar:
        stream = sys.stderr
        tty = hasattr(stream, "isatty") and stream.isatty()
        return cls(label, total, enabled=tty and not quiet, stream=stream)

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if fraction <= 0.0:  # the replay starts now: measure its pace from here
            self.t0 = now
        if fraction < 1.0 and now - self.last < MIN_INTERVAL:
            return
        self.last = now
        fraction = min(max(fraction, 0.0), 1.0)
        filled = int(round(fraction * WIDTH))
        elapsed = now - self.t0
        rate = fraction * self.total / elapsed if elapsed > 0 else 0.0
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (WIDTH - filled)}] "
                          f"{fraction * self.total:5.1f}/{self.total:.1f} s  {rate:4.1f}x real time")
        self.stream.flush()
        self.drawn = True

    def close(self) -> None:
        if self.enabled and self.drawn:
            self.stream.write("\n")
            self.stream.flush()
