"""A URDF that pybullet can load: ``package://`` mesh paths made absolute.

example-robot-data's URDFs name their meshes ``package://example-robot-data/robots/...``
(sometimes with a third slash). pybullet has no ROS package path, so the text
is rewritten with absolute paths into a temporary file next to nothing else.
"""

from __future__ import annotations

import contextlib
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from hwpg_cli.errors import RobotFileError
from hwpg_cli.robot.model_files import ModelFilesNotFound, example_robot_data_dir, model_file

_PACKAGE = re.compile(r"package://+([^/\"'<>\s]+)/")


def resolve_package_uris(text: str, robots_dir: Path) -> str:
    """Replace ``package://PKG/`` by an absolute folder.

    ``example-robot-data`` maps to the folder holding ``robots/``; any other package
    name to ``robots/PKG`` when that folder exists (the older ``package://talos_data/``
    style); unknown packages are left as they are.
    """
    share = robots_dir.parent

    def repl(m: re.Match) -> str:
        pkg = m.group(1)
        if pkg == "example-robot-data":
            return f"{share.as_posix()}/"
        if (robots_dir / pkg).is_dir():
            return f"{(robots_dir / pkg).as_posix()}/"
        return m.group(0)

    return _PACKAGE.sub(repl, text)


@contextlib.contextmanager
def loadable_urdf(relative: str, sole_boxes: tuple[dict[str, str], tuple[float, float, float, float]] | None = None,
                  merge_fixed: bool = True) -> Iterator[tuple[Path, str]]:
    """Yield a temporary copy of a model URDF that pybullet loads well, and the original text.

    The copy has absolute mesh paths, optionally box soles, and its fixed links
    folded into their parents (:func:`merge_fixed_links`).

    Args:
        relative: URDF path relative to example-robot-data's ``robots`` folder.
        sole_boxes: ``(side → sole link, sole rectangle)`` to give the feet box
            collision shapes (:func:`with_sole_boxes`); None keeps the meshes.
        merge_fixed: fold the fixed links.

    Raises:
        RobotFileError: (exit 2) the file is not in the installed example-robot-data.
    """
    try:
        path = model_file(relative)
        robots_dir = example_robot_data_dir()
    except ModelFilesNotFound as exc:
        raise RobotFileError(str(exc)) from exc
    original = resolve_package_uris(path.read_text(encoding="utf-8"), robots_dir)
    text = original
    if sole_boxes is not None:
        text = with_sole_boxes(text, *sole_boxes)
    if merge_fixed:
        text = merge_fixed_links(text)
    with tempfile.TemporaryDirectory(prefix="hwpg-urdf-") as tmp:
        out = Path(tmp) / path.name
        out.write_text(text, encoding="utf-8")
        yield out, original


#: thickness of the sole boxes that replace the feet's collision meshes [m]
SOLE_BOX_THICKNESS = 0.02


def with_sole_boxes(text: str, sole_links: dict[str, str], rect: tuple[float, float, float, float]) -> str:
    """Replace the collision shapes of the feet by boxes of the sole rectangle.

    The link carrying each sole frame (its parent through the fixed joint) loses its
    collision shapes; the sole link gets a box of ``rect = (xmin, xmax, ymin, ymax)``
    [m] whose bottom face is the sole plane. Contacts are then the box's corners and
    the centre of pressure under a foot is well defined (a convex hull of the foot
    mesh touches a plane at one to three points, which rock).
    """
    import xml.etree.ElementTree as ET

    root = ET.fromstring(text)
    parent_of = {j.find("child").get("link"): j.find("parent").get("link")
                 for j in root.iter("joint") if j.find("child") is not None and j.find("parent") is not None}
    links = {link.get("name"): link for link in root.iter("link")}
    xmin, xmax, ymin, ymax = rect
    for side, sole in sole_links.items():
        if sole not in links:
            raise RobotFileError(f"the URDF has no link {sole!r} (sole frame of the {side} foot)")
        foot = parent_of.get(sole)
        for name in (foot, sole):
            if name in links:
                for col in links[name].findall("collision"):
                    links[name].remove(col)
        col = ET.SubElement(links[sole], "collision")
        centre = f"{(xmin + xmax) / 2:.6f} {(ymin + ymax) / 2:.6f} {SOLE_BOX_THICKNESS / 2:.6f}"
        ET.SubElement(col, "origin", xyz=centre,
                      rpy="0 0 0")
        geom = ET.SubElement(col, "geometry")
        ET.SubElement(geom, "box", size=f"{xmax - xmin:.6f} {ymax - ymin:.6f} {SOLE_BOX_THICKNESS:.6f}")
    return ET.tostring(root, encoding="unicode")


def _rpy_quat(rpy: tuple[float, float, float]) -> tuple[float, float, float, float]:
    """Quaternion x, y, z, w of URDF roll-pitch-yaw (R = Rz(y)·Ry(p)·Rx(r))."""
    import math

    r, p, y = (a / 2 for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy)


def fixed_link_offsets(text: str, link: str) -> tuple[str, list[tuple[tuple, tuple]]]:
    """The moving link that carries ``link`` through fixed joints, and the joint origins on the way.

    pybullet's ``URDF_MERGE_FIXED_LINKS`` folds fixed links (the sole frames, sensors)
    into their parent; the frame of a folded link is its carrier's frame composed
    with these origins (``[(xyz, quat_xyzw), ...]``, carrier first).
    """
    import xml.etree.ElementTree as ET

    root = ET.fromstring(text)
    by_child = {j.find("child").get("link"): j for j in root.iter("joint") if j.find("child") is not None}
    chain = []
    current = link
    while current in by_child and by_child[current].get("type") == "fixed":
        j = by_child[current]
        o = j.find("origin")
        xyz = tuple(float(x) for x in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split())
        rpy = tuple(float(x) for x in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split())
        chain.append((xyz, _rpy_quat(rpy)))
        current = j.find("parent").get("link")
    return current, chain[::-1]


def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _matrix_rpy(R) -> tuple[float, float, float]:
    pitch = float(np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0])))
    if abs(np.cos(pitch)) < 1e-9:  # gimbal lock: put everything in yaw
        return 0.0, pitch, float(np.arctan2(-R[0, 1], R[1, 1]))
    return float(np.arctan2(R[2, 1], R[2, 2])), pitch, float(np.arctan2(R[1, 0], R[0, 0]))


def _origin(elem) -> tuple[np.ndarray, np.ndarray]:
    o = elem.find("origin") if elem is not None else None
    xyz = np.array([float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
    rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    return _rpy_matrix(rpy), xyz


def _set_origin(elem, R, p) -> None:
    import xml.etree.ElementTree as ET

    o = elem.find("origin")
    if o is None:
        o = ET.Element("origin")
        elem.insert(0, o)
    o.set("xyz", " ".join(f"{v:.9g}" for v in p))
    o.set("rpy", " ".join(f"{v:.9g}" for v in _matrix_rpy(R)))


def _inertial(link):
    """(mass, CoM, inertia matrix about the CoM in the link frame) of a URDF link."""
    el = link.find("inertial")
    if el is None or el.find("mass") is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    m = float(el.find("mass").get("value"))
    R, c = _origin(el)
    i = el.find("inertia")
    g = {k: float(i.get(k, 0.0)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")} if i is not None else {}
    I_local = np.array([[g.get("ixx", 0), g.get("ixy", 0), g.get("ixz", 0)],
                        [g.get("ixy", 0), g.get("iyy", 0), g.get("iyz", 0)],
                        [g.get("ixz", 0), g.get("iyz", 0), g.get("izz", 0)]])
    return m, c, R @ I_local @ R.T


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
        fixed = [j for j in root.findall("joint") if j.get("type") == "fixed"
                 and j.find("child").get("link") not in keep and j.find("child").get("link") in links]
        if not fixed:
            break
        j = fixed[0]
        parent, child = links[j.find("parent").get("link")], links[j.find("child").get("link")]
        R, p = _origin(j)
        # inertia
        m1, c1, I1 = _inertial(parent)
        m2, c2, I2 = _inertial(child)
        c2, I2 = R @ c2 + p, R @ I2 @ R.T
        m = m1 + m2
        if m2 > 0:
            c = (m1 * c1 + m2 * c2) / m
            inertia = np.zeros((3, 3))
            for mi, ci, Ii in ((m1, c1, I1), (m2, c2, I2)):
                d = ci - c
                inertia += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
            el = parent.find("inertial")
            if el is None:
                el = ET.SubElement(parent, "inertial")
            for sub in list(el):
                el.remove(sub)
            ET.SubElement(el, "origin", xyz=" ".join(f"{v:.9g}" for v in c), rpy="0 0 0")
            ET.SubElement(el, "mass", value=f"{m:.9g}")
            g = inertia
            ET.SubElement(el, "inertia", ixx=f"{g[0, 0]:.9g}", ixy=f"{g[0, 1]:.9g}", ixz=f"{g[0, 2]:.9g}",
                          iyy=f"{g[1, 1]:.9g}", iyz=f"{g[1, 2]:.9g}", izz=f"{g[2, 2]:.9g}")
        # shapes
        for tag in ("visual", "collision"):
            for shape in child.findall(tag):
                Rs, ps = _origin(shape)
                _set_origin(shape, R @ Rs, R @ ps + p)
                parent.append(shape)
        # joints hanging from the child
        for k in root.findall("joint"):
            if k.find("parent").get("link") == child.get("name"):
                Rk, pk = _origin(k)
                _set_origin(k, R @ Rk, R @ pk + p)
                k.find("parent").set("link", parent.get("name"))
        root.remove(j)
        root.remove(child)
        del links[child.get("name")]
    return ET.tostring(root, encoding="unicode")
