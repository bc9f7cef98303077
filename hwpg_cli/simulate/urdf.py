"""A URDF that pybullet can load: mesh paths made absolute, fixed links folded.

example-robot-data's URDFs name their meshes ``package://example-robot-data/robots/...``
(sometimes with a third slash); a user's URDF may use its own package name or
paths relative to the URDF. pybullet has no ROS package path and the copy lives
in a temporary folder, so the text is rewritten with absolute paths.
"""

from __future__ import annotations

import contextlib
import re
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path

import numpy as np

from hwpg_cli.robot.model_files import ModelFilesNotFound, example_robot_data_dir
from hwpg_cli.robot.model_paths import resolve_model_path
from hwpg_cli.robot.robot_file import RobotSpec
from hwpg_cli.simulate.origins import frame_of, set_frame
from hwpg_cli.simulate.sole_contacts import joint_link, sole_frames, soles_only
from hwpg_cli.simulate.weld import weld_joints

_PACKAGE = re.compile(r"package://+([^/\"'<>\s]+)/")


def resolve_package_uris(text: str, robots_dir: Path | None, urdf_dir: Path | None = None) -> str:
    """Make every mesh path of a URDF absolute.

    ``package://example-robot-data/`` maps to the folder holding ``robots/``; any other
    package name to ``robots/PKG`` when that folder exists (the older
    ``package://talos_data/`` style), else to a folder named PKG above the URDF (or the
    folder above the URDF that holds PKG); unknown packages are left as they are. Plain
    relative paths are made relative to the URDF's folder, ``file://`` prefixes dropped.
    """
    share = robots_dir.parent if robots_dir is not None else None
    ancestors = list(urdf_dir.resolve().parents) if urdf_dir is not None else []
    if urdf_dir is not None:
        ancestors.insert(0, urdf_dir.resolve())

    def repl(m: re.Match) -> str:
        pkg = m.group(1)
        if pkg == "example-robot-data" and share is not None:
            return f"{share.as_posix()}/"
        if robots_dir is not None and (robots_dir / pkg).is_dir():
            return f"{(robots_dir / pkg).as_posix()}/"
        for d in ancestors:
            if d.name == pkg:
                return f"{d.as_posix()}/"
            if (d / pkg).is_dir():
                return f"{(d / pkg).as_posix()}/"
        return m.group(0)

    text = _PACKAGE.sub(repl, text)
    if urdf_dir is None:
        return text

    def relative(m: re.Match) -> str:
        name = m.group(2)
        if name.startswith("file://"):
            name = name[len("file://"):]
        if "://" in name or Path(name).is_absolute():
            return f"{m.group(1)}{name}{m.group(3)}"
        return f"{m.group(1)}{(urdf_dir.resolve() / name).as_posix()}{m.group(3)}"

    return _FILENAME.sub(relative, text)


_FILENAME = re.compile(r"""(filename\s*=\s*["'])([^"']+)(["'])""")


@contextlib.contextmanager
def loadable_urdf(spec: RobotSpec, feet: str = "box", merge_fixed: bool = True,
                  weld: Mapping[str, float] | None = None) -> Iterator[tuple[Path, dict[str, tuple[str, list]]]]:
    """Yield a temporary copy of the robot's URDF that pybullet loads well, and its sole frames.

    The copy has absolute mesh paths, collision shapes on the soles only
    (:func:`~hwpg_cli.simulate.sole_contacts.soles_only`), and its fixed links folded
    into their parents (:func:`merge_fixed_links`). The sole frames are side →
    (moving link, placements to the sole frame), for :class:`~hwpg_cli.simulate.world.World`.

    Args:
        spec: the robot file (its URDF is found as in :func:`~hwpg_cli.robot.model_paths.resolve_model_path`).
        feet: ``"box"``: a box of the sole rectangle per foot; ``"mesh"``: the feet's URDF shapes.
        merge_fixed: fold the fixed links.
        weld: joints made fixed at these positions [rad or m] first (:mod:`hwpg_cli.simulate.weld`).

    Raises:
        RobotFileError: (exit 2) the URDF cannot be found.
    """
    path = resolve_model_path(spec.urdf, spec.base_dir, spec.source, "model.urdf")
    try:
        robots_dir: Path | None = example_robot_data_dir()
    except ModelFilesNotFound:
        robots_dir = None
    original = resolve_package_uris(path.read_text(encoding="utf-8"), robots_dir, path.parent)
    soles = sole_frames(spec, original)
    text = soles_only(original, spec, feet)
    if weld:
        text = weld_joints(text, weld)
    if merge_fixed:
        text = merge_fixed_links(text)
    with tempfile.TemporaryDirectory(prefix="hwpg-urdf-") as tmp:
        out = Path(tmp) / path.name
        out.write_text(text, encoding="utf-8")
        yield out, soles


def _inertial(link):
    """(mass, CoM, inertia matrix about the CoM in the link frame) of a URDF link."""
    el = link.find("inertial")
    if el is None or el.find("mass") is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    m = float(el.find("mass").get("value"))
    R, c = frame_of(el)
    i = el.find("inertia")
    g = {k: float(i.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")} if i is not None else {}
    I_local = np.array([[g.get("ixx", 0), g.get("ixy", 0), g.get("ixz", 0)],
                        [g.get("ixy", 0), g.get("iyy", 0), g.get("iyz", 0)],
                        [g.get("ixz", 0), g.get("iyz", 0), g.get("izz", 0)]])
    return m, c, R @ I_local @ R.T


def _fold_inertia(parent, child, R: np.ndarray, p: np.ndarray) -> None:
    """Add ``child``'s inertia (its frame at ``(R, p)`` in ``parent``'s) to ``parent``'s ``<inertial>``."""
    import xml.etree.ElementTree as ET

    m1, c1, I1 = _inertial(parent)
    m2, c2, I2 = _inertial(child)
    if m2 <= 0:
        return
    c2, I2 = R @ c2 + p, R @ I2 @ R.T
    m = m1 + m2
    c = (m1 * c1 + m2 * c2) / m
    g = np.zeros((3, 3))
    for mi, ci, Ii in ((m1, c1, I1), (m2, c2, I2)):  # parallel-axis theorem, about the common CoM
        d = ci - c
        g += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
    el = parent.find("inertial")
    if el is None:
        el = ET.SubElement(parent, "inertial")
    for sub in list(el):
        el.remove(sub)
    ET.SubElement(el, "origin", xyz=" ".join(f"{v:.9g}" for v in c), rpy="0 0 0")
    ET.SubElement(el, "mass", value=f"{m:.9g}")
    ET.SubElement(el, "inertia", ixx=f"{g[0, 0]:.9g}", ixy=f"{g[0, 1]:.9g}", ixz=f"{g[0, 2]:.9g}",
                  iyy=f"{g[1, 1]:.9g}", iyz=f"{g[1, 2]:.9g}", izz=f"{g[2, 2]:.9g}")


def _fold_link(root, joint, parent, child) -> None:
    """Fold ``child`` (attached to ``parent`` by the fixed ``joint``) into ``parent``, and remove both."""
    R, p = frame_of(joint)
    _fold_inertia(parent, child, R, p)
    for tag in ("visual", "collision"):
        for shape in child.findall(tag):
            Rs, ps = frame_of(shape)
            set_frame(shape, R @ Rs, R @ ps + p)
            parent.append(shape)
    for k in root.findall("joint"):  # the joints hanging from the child now hang from the parent
        k_parent = k.find("parent")
        if k_parent is not None and k_parent.get("link") == child.get("name"):
            Rk, pk = frame_of(k)
            set_frame(k, R @ Rk, R @ pk + p)
            k_parent.set("link", parent.get("name", ""))
    root.remove(joint)
    root.remove(child)


def merge_fixed_links(text: str, keep: tuple[str, ...] = ()) -> str:
    """Fold every link attached by a fixed joint into its parent, inertia included.

    pybullet's own ``URDF_MERGE_FIXED_LINKS`` loses the inertial offsets of the
    merged links (on Talos the ankle's CoM moves 6 cm and the whole-body CoM 3 cm),
    so the merge is done here: masses add, the CoM is the mass-weighted mean,
    inertias are moved to it with the parallel-axis theorem; visuals and collisions
    and the joints hanging from the folded link are re-expressed in the parent. A
    fixed link costs as much as a moving one in bullet's multibody solver
    (Talos: 59 links → 32, about 10 % faster per step).

    Args:
        text: URDF text.
        keep: links not to fold.
    """
    import xml.etree.ElementTree as ET

    root = ET.fromstring(text)
    links = {link.get("name"): link for link in root.findall("link")}
    while True:
        j = next((j for j in root.findall("joint") if j.get("type") == "fixed"
                  and joint_link(j, "child") not in keep and joint_link(j, "child") in links), None)
        if j is None:
            return ET.tostring(root, encoding="unicode")
        child = links.pop(joint_link(j, "child"))
        _fold_link(root, j, links[joint_link(j, "parent")], child)
