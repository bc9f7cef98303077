"""The progress line of a batch on stderr: jobs done, failed, rate, time left; only on a terminal."""

from __future__ import annotations

import sys
import time
from typing import TextIO

from hwpg_cli.batch.jobs import JobResult

WIDTH = 24
MIN_INTERVAL = 0.2  # [s] between redraws


class BatchProgress:
    """``update(result)`` after each job; ``clear()`` before printing a line; ``close()`` at the end."""

    def __init__(self, total: int, noun: str, enabled: bool, stream: TextIO | None = None):
        self.total, self.noun, self.enabled = total, noun, enabled
        self.stream = stream or sys.stderr
        self.done = self.failed = 0
        self.t0 = time.perf_counter()
        self.last = float("-inf")
        self.drawn = False

    @classmethod
    def for_terminal(cls, total: int, noun: str, quiet: bool) -> BatchProgress:
        tty = hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
        return cls(total, noun, enabled=tty and not quiet, stream=sys.stderr)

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
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.done < self.total and now - self.last < MIN_INTERVAL and self.drawn:
            return
        self.last = now
        self.stream.write("\r\033[K" + self.line(now))
        self.stream.flush()
        self.drawn = True

    def clear(self) -> None:
        """Erase the line (a job's message is about to be printed); the next update redraws it."""
        if self.enabled and self.drawn:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self.drawn = False

    close = clear
