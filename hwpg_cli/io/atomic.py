"""Atomic file output: a temporary file beside the target, renamed into place.

A failed or interrupted run never leaves a half-written file and never damages
a file the user already had: the old file stays until the new one is complete.

What an output may be (``docs/cli.md``): a new name in an existing folder or an
existing regular file with one link. A symlink is followed (the file it points
to is replaced, the link stays a link). A directory, FIFO, device or socket is
refused, and so is a file with several hard links (a rename would split them) and
a file that is also an input of the command.

Temporary files and folders are named ``.hwpg-tmp-<pid>-…``: the first output
into a folder removes those of processes that no longer run (a run killed by
SIGKILL); those of a live process (another run, or a reused pid) are left alone.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

from hwpg_cli import signals
from hwpg_cli.errors import BadInput, HwpgError

TEMP_PREFIX = ".hwpg-tmp-"
_cleaned: set[str] = set()


def resolve_output(path: Path) -> Path:
    """The file an output path names: a symlink's target (followed to the end), else the path."""
    path = Path(path)
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def check_output_path(path: Path, inputs: Sequence[Path] = (), instead: str = "write elsewhere") -> None:
    """Fail early, before any computation, if ``path`` cannot receive a file.

    Raises:
        BadInput: (exit 2) a folder, a special file, a hard-linked file, one of
            ``inputs``, or a folder that is missing or not writable. ``instead``
            says what to do about a hard-linked file.
    """
    target = resolve_output(path)
    shown = f"{path}" if target == Path(path) else f"{path} (a link to {target})"
    try:
        st = os.stat(target)
    except (FileNotFoundError, NotADirectoryError):  # a new file, or a parent that is no folder (below)
        st = None
    except OSError as exc:
        raise BadInput(f"{shown}: cannot inspect ({exc.strerror or exc})") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise BadInput(f"{shown}: is a directory (expected an output file path)")
        if not stat.S_ISREG(st.st_mode):
            raise BadInput(f"{shown}: is a {_kind(st.st_mode)} (expected a regular file or a new name; "
                           "hwpg does not write into special files)")
        if st.st_nlink > 1:
            raise BadInput(f"{shown}: has {st.st_nlink} hard links (replacing it would split them; "
                           f"expected a file with one link: {instead})")
        for other in inputs:
            with contextlib.suppress(OSError):
                if os.path.samefile(other, target):
                    raise BadInput(f"{shown}: is the input {other} (expected another output file)")
    parent = target.parent if str(target.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise BadInput(f"{shown}: {parent} is not a folder (expected the output file's folder)")
    if not parent.is_dir():
        raise BadInput(f"{shown}: the folder {parent} does not exist (expected an existing folder)")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise BadInput(f"{shown}: the folder {parent} is not writable (expected a folder you can write to)")


def _kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "device"
    return "socket" if stat.S_ISSOCK(mode) else "special file"


def clean_stale_temporaries(folder: Path) -> None:
    """Remove ``.hwpg-tmp-<pid>-*`` files of ``folder`` whose process is gone (once per folder and run)."""
    key = os.path.realpath(folder)
    if key in _cleaned:
        return
    _cleaned.add(key)
    with contextlib.suppress(OSError):
        for entry in os.scandir(folder):
            pid = _owner(entry.name)
            if pid is None or pid == os.getpid() or _alive(pid):
                continue
            with contextlib.suppress(OSError):
                if entry.is_dir(follow_symlinks=False):
                    shutil.rmtree(entry.path)
                else:
                    os.unlink(entry.path)


def _owner(name: str) -> int | None:
    head = name[len(TEMP_PREFIX):].split("-", 1)[0] if name.startswith(TEMP_PREFIX) else ""
    return int(head) if head.isascii() and head.isdigit() else None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def new_temporary(target: Path) -> Path:
    """An empty temporary file beside ``target``, registered for removal on a worker's SIGTERM."""
    folder = target.parent if str(target.parent) else Path(".")
    clean_stale_temporaries(folder)
    fd, name = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{os.getpid()}-", suffix=target.suffix, dir=folder)
    os.close(fd)
    tmp = Path(name)
    signals.live_temporaries.add(tmp)
    return tmp


def new_temporary_folder(target: Path) -> Path:
    """An empty temporary folder beside the folder ``target`` (frames are staged there)."""
    folder = target.parent if str(target.parent) else Path(".")
    clean_stale_temporaries(folder)
    return Path(tempfile.mkdtemp(prefix=f"{TEMP_PREFIX}{os.getpid()}-", dir=folder))


def commit_folder(staging: Path, target: Path) -> None:
    """Move the files of ``staging`` into the folder ``target`` (renaming the folder if ``target`` is new)."""
    signals.raise_pending()
    with signals.deferred():
        if not target.exists():
            os.rename(staging, target)
            return
        for entry in sorted(os.listdir(staging)):
            os.replace(staging / entry, target / entry)
        staging.rmdir()


def discard(tmp: Path) -> None:
    signals.live_temporaries.discard(tmp)
    tmp.unlink(missing_ok=True)


def commit(temps: Sequence[Path], targets: Sequence[Path]) -> None:
    """fsync every temporary file, give it the mode of the file it replaces, rename them all into place.

    Signals are deferred over the renames and a signal received before them
    cancels the commit (nothing is renamed).
    """
    umask = os.umask(0)
    os.umask(umask)
    for t, p in zip(temps, targets):
        with open(t, "rb+") as fh:
            os.fsync(fh.fileno())
        with contextlib.suppress(OSError):
            os.chmod(t, (p.stat().st_mode & 0o7777) if p.exists() else 0o666 & ~umask)
    signals.phase("rename")
    signals.raise_pending()
    with signals.deferred():
        for t, p in zip(temps, targets):
            os.replace(t, p)
            signals.live_temporaries.discard(t)


@contextlib.contextmanager
def atomic_outputs(paths: Sequence[Path], inputs: Sequence[Path] = ()) -> Iterator[list[Path]]:
    """Yield one temporary path per target (same folder); rename them all onto the targets on success.

    All-or-nothing as far as the file system allows: nothing is renamed until every
    file is written, and on any exception (a write error, SIGINT, SIGTERM) every
    temporary file is removed and the targets are left as they were.

    Raises:
        BadInput: (exit 2) a target that cannot be written (:func:`check_output_path`).
        HwpgError: (exit 1) a write error (a full disk, an I/O error), in one line.
    """
    for p in paths:
        check_output_path(Path(p), inputs)
    targets = [resolve_output(Path(p)) for p in paths]
    temps: list[Path] = []
    try:
        for p in targets:
            temps.append(new_temporary(p))
        yield temps
        commit(temps, targets)
    except OSError as exc:
        for t in temps:
            discard(t)
        where = f"{paths[0]}: cannot write" if len(paths) == 1 else f"cannot write {', '.join(map(str, paths))}"
        raise HwpgError(f"{where} ({exc.strerror or exc})") from exc
    except BaseException:
        for t in temps:
            discard(t)
        raise


@contextlib.contextmanager
def atomic_output(path: Path, inputs: Sequence[Path] = ()) -> Iterator[Path]:
    """Yield a temporary path in the target's folder; rename it onto ``path`` on success.

    On any exception (including KeyboardInterrupt and SIGTERM) the temporary file is
    removed and ``path`` is left untouched.
    """
    with atomic_outputs([Path(path)], inputs) as temps:
        yield temps[0]


def write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` into ``path`` with plain writes, so that a full disk is an :class:`OSError`."""
    with open(path, "wb") as fh:
        signals.phase("disk")
        view = memoryview(data)
        while view:
            view = view[fh.write(view):]
