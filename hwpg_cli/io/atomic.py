"""Atomic file output: a temporary file beside the target, renamed into place.

A failed or interrupted run never leaves a half-written file and never damages
a file the user already had: the old file stays until the new one is complete.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from hwpg_cli.errors import BadInput, HwpgError

TEMP_PREFIX = ".hwpg-tmp-"


def check_output_path(path: Path) -> None:
    """Fail early, before any computation, if ``path`` cannot receive a file."""
    if path.is_dir():
        raise BadInput(f"{path}: is a directory (expected an output file path)")
    parent = path.parent if str(path.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise BadInput(f"{path}: {parent} is not a folder (expected the output file's folder)")
    if not parent.is_dir():
        raise BadInput(f"{path}: the folder {parent} does not exist (expected an existing folder)")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise BadInput(f"{path}: the folder {parent} is not writable (expected a folder you can write to)")


@contextlib.contextmanager
def atomic_output(path: Path) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; rename it onto ``path`` on success.

    On any exception (including KeyboardInterrupt) the temporary file is removed
    and ``path`` is left untouched.
    """
    path = Path(path)
    check_output_path(path)
    fd, tmp_name = tempfile.mkstemp(prefix=TEMP_PREFIX, suffix=path.suffix, dir=path.parent or ".")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        if path.exists():
            # Keep the permission bits of the file we replace.
            with contextlib.suppress(OSError):
                os.chmod(tmp, path.stat().st_mode & 0o7777)
        else:
            with contextlib.suppress(OSError):
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, HwpgError):
            raise
        raise HwpgError(f"{path}: cannot write ({exc.strerror or exc})") from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
