"""The progress bar of a replay on stderr (simulated seconds, pace), drawn only when stderr is a terminal."""

from __future__ import annotations

import time
from typing import TextIO

from hwpg_cli.terminal_line import TerminalLine, stderr_is_a_terminal

WIDTH = 30
MIN_INTERVAL = 0.1  # [s] between redraws


class ProgressBar:
    """``progress(fraction)`` redraws the bar; :meth:`close` erases it (before the result table).

    Args:
        label: text before the bar.
        total: simulated seconds the bar stands for (shown as a count).
        enabled: draw at all (False with ``-q`` or when stderr is not a TTY).
    """

    def __init__(self, label: str, total: float, enabled: bool, stream: TextIO | None = None):
        self.terminal = TerminalLine(enabled, stream, MIN_INTERVAL)
        self.label, self.total = label, total
        self.t0 = time.perf_counter()

    @classmethod
    def for_terminal(cls, label: str, total: float, quiet: bool) -> ProgressBar:
        return cls(label, total, enabled=stderr_is_a_terminal() and not quiet)

    def __call__(self, fraction: float) -> None:
        if not self.terminal.enabled:
            return
        now = time.perf_counter()
        if fraction <= 0.0:  # the replay starts now: measure its pace from here
            self.t0 = now
        fraction = min(max(fraction, 0.0), 1.0)
        filled = int(round(fraction * WIDTH))
        elapsed = now - self.t0
        rate = fraction * self.total / elapsed if elapsed > 0 else 0.0
        self.terminal.draw(f"{self.label} [{'#' * filled}{'.' * (WIDTH - filled)}] "
                           f"{fraction * self.total:5.1f}/{self.total:.1f} s  {rate:4.1f}x real time",
                           force=fraction >= 1.0)

    def close(self) -> None:
        self.terminal.close()
