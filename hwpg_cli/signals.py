"""SIGINT and SIGTERM: unwinding cleanly, deferring them over a commit, worker lifetime, fault hooks.

SIGINT raises :class:`KeyboardInterrupt` and SIGTERM :class:`Terminated`, so that
``finally`` blocks remove temporary files and the command exits 130 or 143. Inside
:func:`deferred` (a write into HDF5 or a rename) a signal is only recorded: an
exception raised from inside h5py's C code would be printed as "Exception ignored"
and lost, and the run would go on as if nothing happened. It is raised when the
section ends, before anything is renamed into place.

Batch workers (:func:`init_worker`) die with their parent (Linux
``PR_SET_PDEATHSIG``), remove the temporary files they own and exit at once on
SIGTERM.

Fault injection for tests: ``HWPG_FAULT=PHASE:SIG`` makes :func:`phase` send
``SIG`` (``INT``, ``TERM``, ``KILL``, ``STOP`` …) to this process when it first
reaches ``PHASE``: ``plan``, ``validate`` (planning), ``write`` (inside the HDF5
build), ``rename`` (just before the rename), ``disk`` (before the bytes are
written), ``batch`` (the batch's parent, after a job's file), ``simulate`` (the
replay), ``frames`` (after a frame). ``HWPG_FAULT=PHASE:ENOSPC`` makes it raise
the "no space left on device" error of a full disk instead.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import shutil
import signal
import sys
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

EXIT_SIGINT = 130
EXIT_SIGTERM = 143
FAULT_ENV = "HWPG_FAULT"
_PR_SET_PDEATHSIG = 1


class Terminated(BaseException):
    """Raised by the SIGTERM handler so that ``finally`` blocks clean up."""


_depth = 0  # nesting of deferred() sections
_pending: list[int] = []  # signals received inside them
#: temporary files and folders this process is writing, removed by a worker's SIGTERM handler
live_temporaries: set[Path] = set()


def _raise_for(signum: int) -> None:
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise Terminated


def _handler(signum: int, frame: FrameType | None) -> None:  # noqa: ARG001 - signal handler signature
    if _depth:
        _pending.append(signum)
        return
    _raise_for(signum)


def install() -> None:
    """Handle SIGINT and SIGTERM in the main process, deferred until :func:`started`.

    Called first thing at import of the entry point: a signal during the imports
    (seconds on a loaded machine) then waits for the code that reports it.
    """
    global _depth
    if signal.getsignal(signal.SIGTERM) is not _handler:
        _depth += 1
    signal.signal(signal.SIGINT, _handler)
    signal.signal(signal.SIGTERM, _handler)


def started() -> None:
    """End the start-up deferral of :func:`install`: raise a signal that came during it."""
    global _depth
    _depth = max(0, _depth - 1)
    raise_pending()


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Record SIGINT/SIGTERM instead of raising them inside; raise the first one when the section ends."""
    global _depth
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
    raise_pending()


def raise_pending() -> None:
    """Raise the signal recorded inside a :func:`deferred` section, if any (outside every section)."""
    if _pending and not _depth:
        signum = _pending[0]
        _pending.clear()
        _raise_for(signum)


def _worker_sigterm(signum: int, frame: FrameType | None) -> None:  # noqa: ARG001
    for path in list(live_temporaries):
        with contextlib.suppress(OSError):
            if path.is_dir():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink()
    os._exit(EXIT_SIGTERM)


def init_worker(parent_pid: int) -> None:
    """Set up a batch worker process: SIGINT left to the parent, SIGTERM exits cleanly, dies with its parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _worker_sigterm)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(EXIT_SIGTERM)


def stop_workers(processes: list) -> None:
    """End a batch's worker processes: SIGTERM (they remove their temporary files), then SIGKILL."""
    for proc in processes:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            proc.terminate()
    for proc in processes:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            proc.join(5.0)
            if proc.is_alive():
                proc.kill()
                proc.join(1.0)


def phase(name: str) -> None:
    """Fault-injection point: act as ``HWPG_FAULT`` says when it names this phase (tests only)."""
    spec = os.environ.get(FAULT_ENV)
    if not spec:
        return
    where, _, what = spec.partition(":")
    if where != name:
        return
    if what == "ENOSPC":
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    os.environ.pop(FAULT_ENV)  # once per process
    os.kill(os.getpid(), getattr(signal, f"SIG{what or 'TERM'}"))
