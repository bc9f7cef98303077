"""Output folders, created the same way by every subcommand (plan, simulate, plot, export, view).

A missing folder on an output path is created with its parents (``mkdir -p``),
before any computation; a path component that is a file, or a folder that
cannot be created, is a one-line bad-input error (exit 2). Only folders are
created here; the files themselves are written atomically (:mod:`.atomic`).
"""

from __future__ import annotations

from pathlib import Path

from hwpg_cli.errors import BadInput


def prepare_output_dir(folder: Path, option: str = "-o") -> Path:
    """Create ``folder`` and its parents if missing; return it.

    Raises:
        BadInput: ``folder`` (or a parent) exists and is not a folder, or cannot be created.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise BadInput(f"{option} {folder}: exists and is not a folder (expected a folder, or a path to create one)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise BadInput(f"{option} {folder}: a part of the path is a file, not a folder (expected folders)") from None
    except OSError as exc:
        raise BadInput(f"{option} {folder}: cannot create the folder ({exc.strerror or exc}; expected a path "
                       "where you can create folders)") from None
    return folder


def prepare_output_file(path: Path, option: str = "-o") -> Path:
    """Create the folder that will hold the file ``path`` (see :func:`prepare_output_dir`); return ``path``.

    Raises:
        BadInput: ``path`` is a folder, or its folder cannot be created.
    """
    path = Path(path)
    if path.is_dir():
        raise BadInput(f"{option} {path}: is a folder (expected a file path)")
    if str(path.parent) not in ("", "."):
        prepare_output_dir(path.parent, option)
    return path
