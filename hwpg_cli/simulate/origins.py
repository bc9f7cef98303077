"""The ``<origin>`` of a URDF element as a rotation matrix and a translation, read and written."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from hwpg_cli.geometry.rotations import matrix_to_rpy, rpy_to_matrix


def frame_of(elem) -> tuple[np.ndarray, np.ndarray]:
    """(rotation, translation [m]) of an element's ``<origin>`` (identity without one)."""
    o = elem.find("origin") if elem is not None else None
    xyz = np.array([float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
    rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    return rpy_to_matrix(rpy), xyz


def set_frame(elem, R, p) -> None:
    """Write ``(R, p)`` as the element's ``<origin>`` (created if missing)."""
    o = elem.find("origin")
    if o is None:
        o = ET.Element("origin")
        elem.insert(0, o)
    o.set("xyz", " ".join(f"{v:.9g}" for v in p))
    o.set("rpy", " ".join(f"{v:.9g}" for v in matrix_to_rpy(R)))
