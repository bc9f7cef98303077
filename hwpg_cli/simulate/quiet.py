"""Silence what pybullet's C++ code prints on file descriptors 1 and 2.

pybullet writes its build time, URDF warnings and link-merging traces with
``printf``, which Python's ``sys.stdout`` redirection cannot catch. hwpg's
stdout carries data (the result table) and its stderr one-line messages, so
the native output is sent to a temporary file instead; ``HWPG_DEBUG=1``
(``hwpg --debug``) lets it through.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator


@contextlib.contextmanager
def native_output_silenced() -> Iterator[None]:
    """Redirect fds 1 and 2 to a temporary file for the duration of the block."""
    if os.environ.get("HWPG_DEBUG", "") not in ("", "0"):
        yield
        return
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    saved = []
    try:
        sink = tempfile.TemporaryFile()  # noqa: SIM115 - lives until the caller's block ends (closed below)
        for fd in (1, 2):
            try:
                saved.append((fd, os.dup(fd)))
                os.dup2(sink.fileno(), fd)
            except OSError:
                pass
    except OSError:
        yield
        return
    try:
        yield
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        sink.close()


def import_pybullet():
    """Import pybullet without its build-time banner on stderr."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with native_output_silenced():
        import pybullet
    return pybullet
