"""Locate the robot model files shipped by the ``example-robot-data`` package.

The PyPI package ``example-robot-data`` (≥ 4.4) holds only data files, installed
under ``<site-packages>/cmeel.prefix/share/example-robot-data/robots``; there is no
importable module.  We find that folder through the installed distribution, never
through a machine-specific path.
"""

from __future__ import annotations

import csv
import functools
import importlib.metadata
from collections.abc import Iterator
from pathlib import Path

DISTRIBUTION = "example-robot-data"


class ModelFilesNotFound(LookupError):
    """The example-robot-data package (or a file inside it) cannot be found."""


@functools.cache
def example_robot_data_dir() -> Path:
    """Return the ``robots`` folder of the installed example-robot-data package."""
    try:
        dist = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelFilesNotFound(
            f"the Python package {DISTRIBUTION!r} is not installed (pip install {DISTRIBUTION})"
        ) from exc
    for parts in _installed_files(dist):
        if "example-robot-data" in parts and "robots" in parts:
            i = parts.index("robots")
            if i > 0 and parts[i - 1] == "example-robot-data":
                return Path(str(dist.locate_file(Path(*parts[: i + 1]))))
    raise ModelFilesNotFound(f"{DISTRIBUTION} is installed but has no robots/ folder")


def _installed_files(dist: importlib.metadata.Distribution) -> Iterator[tuple[str, ...]]:
    """The parts of every path ``dist`` installed, from its RECORD read as CSV text: ``dist.files``
    makes a path object of each of its ~1000 files first, 10 ms of every ``hwpg plan``."""
    record = dist.read_text("RECORD")
    if record is None:  # not a wheel's .dist-info (an egg's installed-files.txt): pathlib's way
        yield from (f.parts for f in dist.files or ())
        return
    for row in csv.reader(record.splitlines()):
        if row:
            yield tuple(row[0].split("/"))


def example_robot_data_version() -> str:
    """Version string of the installed example-robot-data package."""
    return importlib.metadata.version(DISTRIBUTION)


def model_file(relative: str) -> Path:
    """Absolute path of a file given relative to example-robot-data's ``robots`` folder.

    Args:
        relative: e.g. ``"talos_data/robots/talos_reduced.urdf"``.
    """
    path = example_robot_data_dir() / relative
    if not path.is_file():
        raise ModelFilesNotFound(
            f"{relative!r} is not in example-robot-data {example_robot_data_version()} "
            f"(looked in {example_robot_data_dir()})"
        )
    return path
