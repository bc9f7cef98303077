"""The progress line of a batch on stderr: jobs done, failed, rate, time left; only on a terminal."""

from __future__ import annotations

import time
from typing import TextIO

from hwpg_cli.batch.jobs import JobResult
from hwpg_cli.terminal_line import TerminalLine, stderr_is_a_terminal

WIDTH = 24
MIN_INTERVAL = 0.2  # [s] between redraws


class BatchProgress:
    """``update(result)`` after each job; ``clear()`` before printing a line; ``close()`` at the end."""

    def __init__(self, total: int, noun: str, enabled: bool, stream: TextIO | None = None):
        self.total, self.noun = total, noun
        self.terminal = TerminalLine(enabled, stream, MIN_INTERVAL)
        self.done = self.failed = 0
        self.t0 = time.perf_counter()

    @classmethod
    def for_terminal(cls, total: int, noun: str, quiet: bool) -> BatchProgress:
        return cls(total, noun, enabled=stderr_is_a_terminal() and not quiet)

    def line(self, now: float) -> str:
        """``plans [######......]  12/40  1 failed  2.3/s  0:12 left``."""
        elapsed = now - self.t0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        eta = f"{int(left) // 60}:{int(left) % 60:02d} left" if left == left else "-:-- left"
        filled = int(round(WIDTH * self.done / max(self.total, 1)))
        return (f"{self.noun} [{'#' * filled}{'.' * (WIDTH - filled)}] {self.done}/{self.total}  "
                f"{self.failed} failed  {rate:.2f}/s  {eta}")

    def update(self, result: JobResult) -> None:
        self.done += 1
        self.failed += result.exit_code != 0
        self.draw()

    def draw(self) -> None:
        """Redraw the line (at most every :data:`MIN_INTERVAL`, except the last)."""
        if self.terminal.enabled:
            self.terminal.draw(self.line(time.perf_counter()), force=self.done >= self.total)

    def clear(self) -> None:
        """Erase the line (a job's message is about to be printed); the next update redraws it."""
        self.terminal.clear()

    close = clear
