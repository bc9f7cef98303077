"""The replay touches the ground with the soles only.

A walking pattern plans contacts for the soles; a shin or a knee mesh that
reaches below the sole plane (Unitree G1's shins reach below its ankle frame)
must not carry the robot. So every collision shape of the model goes, except,
with ``--feet box`` (the default), one box per foot on the sole rectangle
(bottom face on the sole plane) and, with ``--feet mesh``, the URDF's own
shapes of the links below each ankle joint.

The sole frame of the robot file (a URDF link or joint, moved by the robot
file's offset) is mapped to the moving link pybullet keeps and the placement
from that link to the sole.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from hwpg_cli.errors import RobotFileError
from hwpg_cli.geometry.rotations import rpy_to_matrix, rpy_to_quat
from hwpg_cli.robot.robot_file import SIDES, RobotSpec

#: thickness of the sole boxes that replace the feet's collision meshes [m]
SOLE_BOX_THICKNESS = 0.02

Placement = tuple[tuple[float, float, float], tuple[float, float, float, float]]


def rpy_quat(rpy) -> tuple[float, float, float, float]:
    """Quaternion x, y, z, w of URDF roll-pitch-yaw (R = Rz(y)·Ry(p)·Rx(r))."""
    x, y, z, w = (float(v) for v in rpy_to_quat(np.asarray(rpy, dtype=float)))
    return x, y, z, w


def kinematic_joints(root: ET.Element) -> list[ET.Element]:
    """The ``<joint>`` elements of the tree (a ``<transmission>`` names joints too, without links)."""
    return [j for j in root.iter("joint") if j.find("child") is not None and j.find("parent") is not None]


def joint_link(joint: ET.Element, tag: str) -> str:
    """The link a URDF joint names as its ``parent`` or ``child``, or a RobotFileError."""
    el = joint.find(tag)
    name = el.get("link") if el is not None else None
    if name is None:
        raise RobotFileError(f"the URDF joint {joint.get('name')!r} has no {tag} link (expected <{tag} link=...>)")
    return name


def _joints_by_child(root: ET.Element) -> dict[str, ET.Element]:
    return {joint_link(j, "child"): j for j in kinematic_joints(root)}


def sole_link(root: ET.Element, frame: str, side: str) -> str:
    """The URDF link whose frame is the robot file's ``sole_frame`` (a link, or a joint: its child)."""
    links = {link.get("name") for link in root.iter("link")}
    if frame in links:
        return frame
    for j in kinematic_joints(root):
        if j.get("name") == frame:
            return joint_link(j, "child")
    raise RobotFileError(f"the URDF has no link or joint {frame!r} (sole frame of the {side} foot)")


def fixed_link_offsets(text: str, link: str) -> tuple[str, list[Placement]]:
    """The moving link that carries ``link`` through fixed joints, and the joint origins on the way.

    pybullet folds fixed links (the sole frames, sensors) into their parent; the
    frame of a folded link is its carrier's frame composed with these origins
    (``[(xyz, quat_xyzw), ...]``, carrier first).
    """
    by_child = _joints_by_child(ET.fromstring(text))
    chain = []
    current = link
    while current in by_child and by_child[current].get("type") == "fixed":
        j = by_child[current]
        o = j.find("origin")
        x, y, z = (float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split())
        r, p, w = (float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split())
        chain.append(((x, y, z), rpy_quat((r, p, w))))
        current = joint_link(j, "parent")
    return current, chain[::-1]


def sole_frames(spec: RobotSpec, text: str) -> dict[str, tuple[str, list[Placement]]]:
    """side → (moving link carrying the sole frame, placements from it to the sole frame)."""
    root = ET.fromstring(text)
    out = {}
    for side in SIDES:
        leg = spec.legs[side]
        carrier, chain = fixed_link_offsets(text, sole_link(root, leg.sole_frame, side))
        if leg.has_offset:
            off = leg.sole_offset
            chain = chain + [((off[0], off[1], off[2]), rpy_quat(off[3:]))]
        out[side] = (carrier, chain)
    return out


def _descendants(root: ET.Element, link: str) -> set[str]:
    children: dict[str, list[str]] = {}
    for j in kinematic_joints(root):
        children.setdefault(joint_link(j, "parent"), []).append(joint_link(j, "child"))
    out, todo = set(), [link]
    while todo:
        cur = todo.pop()
        if cur not in out:
            out.add(cur)
            todo += children.get(cur, [])
    return out


def foot_links(root: ET.Element, spec: RobotSpec) -> set[str]:
    """Links below each leg's last joint (the feet)."""
    out: set[str] = set()
    for side in SIDES:
        ankle = spec.legs[side].joints[-1]
        joint = next((j for j in root.iter("joint") if j.get("name") == ankle), None)
        if joint is None or joint.find("child") is None:
            raise RobotFileError(f"the URDF has no joint {ankle!r} ({side} leg)")
        out |= _descendants(root, joint_link(joint, "child"))
    return out


def soles_only(text: str, spec: RobotSpec, feet: str) -> str:
    """The URDF with collision shapes on the soles only (``feet``: ``"box"`` or ``"mesh"``)."""
    root = ET.fromstring(text)
    keep = foot_links(root, spec) if feet == "mesh" else set()
    links = {link.get("name"): link for link in root.iter("link")}
    for name, link in links.items():
        if name not in keep:
            for col in link.findall("collision"):
                link.remove(col)
    if feet == "box":
        s = spec.sole
        for side in SIDES:
            leg = spec.legs[side]
            _add_box(links[sole_link(root, leg.sole_frame, side)], leg.sole_offset,
                     ((s.xmin + s.xmax) / 2, (s.ymin + s.ymax) / 2), (s.xmax - s.xmin, s.ymax - s.ymin))
    return ET.tostring(root, encoding="unicode")


def _add_box(link: ET.Element, offset: tuple[float, ...], centre: tuple[float, float],
             size: tuple[float, float]) -> None:
    """A box of the sole rectangle whose bottom face is the sole plane of ``offset`` in ``link``."""
    R = rpy_to_matrix(offset[3:])
    p = np.array(offset[:3]) + R @ np.array([centre[0], centre[1], SOLE_BOX_THICKNESS / 2])
    col = ET.SubElement(link, "collision")
    ET.SubElement(col, "origin", xyz=" ".join(f"{v:.9g}" for v in p), rpy=" ".join(f"{v:.9g}" for v in offset[3:]))
    geom = ET.SubElement(col, "geometry")
    ET.SubElement(geom, "box", size=f"{size[0]:.6f} {size[1]:.6f} {SOLE_BOX_THICKNESS:.6f}")
