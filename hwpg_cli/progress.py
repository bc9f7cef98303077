"""A progress line on stderr for a plan that runs longer than a moment, drawn only on a terminal.

The stages of a plan are single vectorised calls, so the line says which stage runs and for
how long, with a bar of the plan's share done so far (each stage weighted by its typical
share of a plan's time); a thread redraws it while a stage runs.
"""

from __future__ import annotations

import os
import threading
import time
from typing import TextIO

from hwpg_cli.terminal_line import TerminalLine, stderr_is_a_terminal

WIDTH = 24
#: seconds before the line appears (HWPG_PROGRESS_DELAY overrides it; tests set 0)
DELAY = 2.0
#: typical share of a plan's time per stage (the 60 s walk; the rest is shared evenly)
WEIGHTS = {"zmp reference": 0.03, "feet": 0.01, "stage 1": 0.03, "posture (stage 1)": 0.08,
           "multibody ZMP (stage 1)": 0.04, "stage 2": 0.02, "posture (stage 2)": 0.08,
           "multibody ZMP (stage 2)": 0.04, "validation": 0.45, "writing": 0.22}


class PlanProgress:
    """``stage(name)`` when a stage starts; :meth:`close` erases the line.

    Args:
        label: what is planned (the script's name).
        enabled: draw at all (False with ``-q`` or when stderr is not a terminal).
    """

    def __init__(self, label: str, enabled: bool, stream: TextIO | None = None):
        self.line = TerminalLine(enabled, stream)
        self.enabled, self.label = enabled, label
        self.delay = float(os.environ.get("HWPG_PROGRESS_DELAY", DELAY))
        self.t0 = time.perf_counter()
        self.name, self.done = "starting", 0.0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if enabled:
            self._thread = threading.Thread(target=self._tick, daemon=True)
            self._thread.start()

    @classmethod
    def for_terminal(cls, label: str, quiet: bool) -> PlanProgress:
        return cls(label, enabled=stderr_is_a_terminal() and not quiet)

    def stage(self, name: str) -> None:
        with self._lock:
            self.done += WEIGHTS.get(self.name, 0.0)
            self.name = name
        self._draw()

    def _tick(self) -> None:
        while not self._stop.wait(0.25):
            self._draw()

    def _draw(self) -> None:
        elapsed = time.perf_counter() - self.t0
        if not self.enabled or elapsed < self.delay:
            return
        with self._lock:
            filled = int(round(min(self.done, 1.0) * WIDTH))
            text = f"{self.label}: [{'#' * filled}{'.' * (WIDTH - filled)}] {self.name}, {elapsed:.1f} s"
        self.line.draw(text)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self.line.close()
