"""Where a robot file's model files are, and where their meshes are.

``model.urdf`` / ``model.srdf`` may be absolute, relative to the robot file's
folder (``base_dir``), or relative to example-robot-data's ``robots/`` folder;
they are tried in that order. Mesh paths inside a URDF may be
``package://PKG/...`` (PKG an example-robot-data folder, or a folder above the
URDF), relative to the URDF's folder, ``file://`` or absolute.
"""

from __future__ import annotations

from pathlib import Path

from hwpg_cli.errors import RobotFileError
from hwpg_cli.robot.model_files import ModelFilesNotFound, example_robot_data_dir, example_robot_data_version


def _erd_dir() -> Path | None:
    try:
        return example_robot_data_dir()
    except ModelFilesNotFound:
        return None


def resolve_model_path(written: str, base_dir: str, source: str, key: str) -> Path:
    """The file ``written`` names, or a one-line :class:`RobotFileError` listing where it was looked for."""
    p = Path(written).expanduser()
    tried: list[str] = []
    if p.is_absolute():
        if p.is_file():
            return p
        tried.append(str(p))
    else:
        if base_dir:
            cand = Path(base_dir) / p
            if cand.is_file():
                return cand
            tried.append(str(cand))
        erd = _erd_dir()
        if erd is not None:
            cand = erd / p
            if cand.is_file():
                return cand
            tried.append(f"{cand} (example-robot-data {example_robot_data_version()})")
        else:
            tried.append("example-robot-data (not installed)")
    raise RobotFileError(f"{source}: {key}: no file {written!r} (looked for {'; '.join(tried)}; expected an "
                         "absolute path, a path relative to the robot file, or one inside example-robot-data's "
                         "robots/ folder, e.g. talos_data/robots/talos_reduced.urdf)")


def package_dirs(urdf: Path) -> list[str]:
    """Folders under which ``package://PKG/`` mesh paths of ``urdf`` are looked for.

    pinocchio looks for ``<dir>/PKG/...`` in each: example-robot-data's ``share`` folder
    and its ``robots/`` folder, then every folder above the URDF (a model copied
    anywhere keeps ``package://my_robot/meshes/...`` working when it lies under ``my_robot/``).
    """
    dirs: list[str] = []
    erd = _erd_dir()
    if erd is not None:
        dirs += [str(erd.parent.parent), str(erd.parent), str(erd)]
    dirs += [str(d) for d in Path(urdf).resolve().parents]
    return dirs
