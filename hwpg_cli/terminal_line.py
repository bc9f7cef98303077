"""One status line on stderr, redrawn in place: the progress lines of plan, batches and simulate.

Drawn only when enabled (stderr is a terminal and no ``-q``); otherwise every call
does nothing, so a pipe or a log file never sees a carriage return.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import TextIO

#: carriage return, then erase to the end of the line (VT100, every terminal emulator)
ERASE = "\r\033[K"


def stderr_is_a_terminal() -> bool:
    return hasattr(sys.stderr, "isatty") and sys.stderr.isatty()


class TerminalLine:
    """``draw(text)`` replaces the line; ``clear()`` erases it (before other output); ``close()`` at the end.

    Args:
        enabled: draw at all (False with ``-q`` or when the stream is not a terminal).
        stream: where to draw (stderr).
        min_interval: least time between two redraws [s]; ``draw(..., force=True)`` ignores it.

    Safe to call from several threads (a redraw thread and the main one).
    """

    def __init__(self, enabled: bool, stream: TextIO | None = None, min_interval: float = 0.0):
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.min_interval = min_interval
        self.drawn = False
        self.last = float("-inf")
        self._lock = threading.Lock()

    @classmethod
    def on_stderr(cls, quiet: bool, min_interval: float = 0.0) -> TerminalLine:
        """A line on stderr, enabled when stderr is a terminal and not ``quiet``."""
        return cls(stderr_is_a_terminal() and not quiet, sys.stderr, min_interval)

    def draw(self, text: str, force: bool = False) -> bool:
        """Show ``text`` in place of the line (at most every ``min_interval``); True if drawn."""
        if not self.enabled:
            return False
        now = time.perf_counter()
        with self._lock:
            if not force and self.drawn and now - self.last < self.min_interval:
                return False
            self.last = now
            self.stream.write(ERASE + text)
            self.stream.flush()
            self.drawn = True
        return True

    def clear(self) -> None:
        """Erase the line if it is shown (the next :meth:`draw` shows it again)."""
        with self._lock:
            if self.enabled and self.drawn:
                self.stream.write(ERASE)
                self.stream.flush()
                self.drawn = False

    close = clear
