"""The one geometry module (hwpg_cli/geometry): hulls against scipy's qhull, rotations against pinocchio."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull

from hwpg_cli.geometry.polygons import (
    HULL_DECIMALS,
    HULL_TOLERANCE,
    PolygonSet,
    convex_hull,
    placed_rectangle,
    signed_distance,
)
from hwpg_cli.geometry.rotations import (
    matrix_to_quat,
    matrix_to_rpy,
    quat_to_matrix,
    quat_to_rpy,
    rotate,
    rpy_to_matrix,
    rpy_to_quat,
    yaw_pitch_to_quat,
    yaw_to_quat,
)

RNG = np.random.default_rng(20261218)


def _area(poly: np.ndarray) -> float:
    """Shoelace area [m²], > 0 for a counter-clockwise polygon."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _same_vertices(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = (np.asarray(v, float)[np.lexsort(np.asarray(v, float).T[::-1])] for v in (a, b))
    return a.shape == b.shape and np.allclose(a, b, rtol=0, atol=1e-14)


def test_tolerance_is_one_number():
    # the rounding grid and the turn tolerance are the same 1e-15, written once each
    assert math.isclose(HULL_TOLERANCE, 10.0 ** -HULL_DECIMALS)


@pytest.mark.parametrize("n, scale", [(3, 1.0), (8, 0.1), (12, 1.0), (40, 3.0), (200, 1e-3)])
def test_hull_matches_qhull_on_random_points(n, scale):
    for _ in range(40):
        pts = RNG.normal(size=(n, 2)) * scale + RNG.uniform(-2, 2, size=2)
        hull = convex_hull(pts)
        ref = ConvexHull(pts)
        assert _same_vertices(hull, pts[ref.vertices])
        assert _area(hull) == pytest.approx(ref.volume, rel=1e-12)  # counter-clockwise, same area
        # every input point inside or on the hull, every vertex on it
        assert np.all(signed_distance(hull, pts) >= -1e-12)
        assert np.allclose(signed_distance(hull, hull), 0.0, atol=1e-12)


def test_hull_of_two_soles_in_double_support():
    rect = (-0.1, 0.13, -0.065, 0.065)
    left = placed_rectangle(0.2, 0.1, math.radians(20), rect)
    right = placed_rectangle(0.0, -0.1, 0.0, rect)
    pts = np.vstack((left, right))
    hull = convex_hull(pts)
    assert _same_vertices(hull, pts[ConvexHull(pts).vertices])
    assert _area(hull) == pytest.approx(ConvexHull(pts).volume, rel=1e-12)


def test_hull_drops_duplicates_and_collinear_points():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    mids = np.array([[0.5, 0], [1, 0.5], [0.5, 1], [0, 0.5], [0.25, 0]])
    pts = np.vstack((square, square, mids, square + 1e-17, [[0.5, 0.5]]))
    hull = convex_hull(pts)
    assert hull.shape == (4, 2) and _same_vertices(hull, square)
    assert _area(hull) == pytest.approx(1.0)
    # the lowest-leftmost vertex first, then counter-clockwise (Andrew's order)
    assert np.array_equal(hull, square)


@pytest.mark.parametrize("pts, expected", [
    (np.empty((0, 2)), np.empty((0, 2))),
    (np.array([[0.3, 0.2]]), np.array([[0.3, 0.2]])),
    (np.array([[0.3, 0.2], [0.3, 0.2]]), np.array([[0.3, 0.2]])),
    (np.array([[1.0, 1.0], [0.0, 0.0]]), np.array([[0.0, 0.0], [1.0, 1.0]])),
    # all on one line: the segment's two ends
    (np.array([[0.0, 0.0], [2.0, 1.0], [1.0, 0.5], [0.5, 0.25], [2.0, 1.0]]), np.array([[0.0, 0.0], [2.0, 1.0]])),
])
def test_degenerate_hulls(pts, expected):
    hull = convex_hull(pts)
    assert hull.shape == expected.shape and np.array_equal(hull, expected)


def test_tiny_polygons_at_the_tolerance():
    # a 1e-7 m square turns by 1e-14 m² > the tolerance: kept; qhull agrees
    tiny = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]) * 1e-7 + [0.4, -0.2]
    hull = convex_hull(tiny)
    assert hull.shape == (4, 2) and _area(hull) == pytest.approx(ConvexHull(tiny).volume, rel=1e-6)
    # a 1e-9 m square turns by 1e-18 m² (below the tolerance): no area is claimed
    assert abs(_area(convex_hull(tiny * 1e-2))) < HULL_TOLERANCE


def test_signed_distance_against_the_analytic_square():
    square = convex_hull(np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float))
    pts = np.array([[1, 1], [0.5, 1], [3, 1], [3, 3], [-1, -1], [1, 0]], float)
    expected = [1.0, 0.5, -1.0, -math.sqrt(2), -math.sqrt(2), 0.0]
    assert np.allclose(signed_distance(square, pts), expected)
    # a segment and a point have no inside
    assert np.allclose(signed_distance(square[:2], np.array([[1.0, 1.0]])), [-1.0])
    assert np.allclose(signed_distance(square[:1], np.array([[3.0, 4.0]])), [-5.0])


def test_signed_distances_of_many_polygons_against_a_dense_boundary():
    # independent truth: qhull's half-planes say inside or out, the distance to the boundary is the
    # smallest to 4000 points along it (a convex polygon's inside distance is to its nearest edge)
    hulls, truth, points, which = [], [], [], []
    for i in range(6):
        pts = RNG.normal(size=(int(RNG.integers(3, 12)), 2)) * 0.1 + RNG.uniform(-1, 1, size=2)
        hull = convex_hull(pts)
        qh = ConvexHull(pts)
        edge = np.roll(hull, -1, axis=0) - hull
        u = np.linspace(0.0, 1.0, 4000 // hull.shape[0], endpoint=False)
        boundary = (hull[:, None, :] + u[None, :, None] * edge[:, None, :]).reshape(-1, 2)
        p = RNG.uniform(-0.3, 0.3, size=(300, 2)) + pts.mean(axis=0)
        inside = np.all(p @ qh.equations[:, :2].T + qh.equations[:, 2] <= 0, axis=1)
        d = np.linalg.norm(p[:, None, :] - boundary[None], axis=2).min(axis=1)
        hulls.append(hull)
        truth.append(np.where(inside, d, -d))
        points.append(p)
        which.append(np.full(p.shape[0], i))
    got = PolygonSet.of(hulls).distances(np.concatenate(which), np.vstack(points))
    assert np.allclose(got, np.concatenate(truth), atol=5e-4)  # the boundary's spacing
    assert np.array_equal(np.sign(got), np.sign(np.concatenate(truth)))
    for i, h in enumerate(hulls):  # the one-polygon form is the same numbers
        assert np.array_equal(signed_distance(h, points[i]), got[np.concatenate(which) == i])


def _random_quats(n: int) -> np.ndarray:
    q = RNG.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_quaternion_matrix_against_pinocchio():
    quats = _random_quats(200)
    R = quat_to_matrix(quats * 3.0)  # normalised first
    for q, r in zip(quats, R, strict=True):
        ref = pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()
        assert np.allclose(r, ref, atol=1e-14)
    back = matrix_to_quat(R)
    assert np.all(back[:, 3] >= 0)
    assert np.allclose(back, quats * np.sign(quats[:, 3:4]), atol=1e-14)


def test_rpy_against_pinocchio_and_round_trips():
    rpy = RNG.uniform([-math.pi, -math.pi / 2 + 1e-3, -math.pi], [math.pi, math.pi / 2 - 1e-3, math.pi], (200, 3))
    R = rpy_to_matrix(rpy)
    for a, r in zip(rpy, R, strict=True):
        assert np.allclose(r, pin.rpy.rpyToMatrix(*a), atol=1e-14)
    assert np.allclose(matrix_to_rpy(R), rpy, atol=1e-9)
    q = rpy_to_quat(rpy)
    assert np.allclose(quat_to_matrix(q), R, atol=1e-14)
    assert np.allclose(quat_to_rpy(q), rpy, atol=1e-9)
    # leading shapes pass through; one triple gives one matrix
    assert rpy_to_matrix(rpy.reshape(10, 20, 3)).shape == (10, 20, 3, 3)
    assert np.allclose(rpy_to_matrix((0.1, 0.2, 0.3)), pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), atol=1e-15)


def test_rpy_at_gimbal_lock_still_gives_the_matrix():
    for pitch in (math.pi / 2, -math.pi / 2):
        R = rpy_to_matrix((0.3, pitch, 0.2))
        rpy = matrix_to_rpy(R)  # no warning escapes (the suite turns warnings into errors where set)
        assert rpy[1] == pytest.approx(pitch)
        assert np.allclose(rpy_to_matrix(rpy), R, atol=1e-12)


def test_yaw_pitch_quaternions_and_rotate():
    yaw = RNG.uniform(-7, 7, 100)  # beyond ±π: the quaternion follows the yaw continuously
    pitch = RNG.uniform(-1.2, 1.2, 100)
    q = yaw_pitch_to_quat(yaw, pitch)
    for y, p, qq in zip(yaw, pitch, q, strict=True):
        ref = pin.utils.rpyToMatrix(0.0, 0.0, y) @ pin.utils.rpyToMatrix(0.0, p, 0.0)
        assert np.allclose(quat_to_matrix(qq), ref, atol=1e-14)
    assert np.allclose(q[:, 3], np.cos(yaw / 2) * np.cos(pitch / 2))  # the product's sign, not w >= 0
    z = yaw_to_quat(yaw)
    assert np.allclose(z[:, :2], 0) and np.allclose(z[:, 2:], np.column_stack((np.sin(yaw / 2), np.cos(yaw / 2))))
    v = RNG.normal(size=(100, 3))
    assert np.allclose(rotate(q, v), np.einsum("nij,nj->ni", quat_to_matrix(q), v))
    # one vector by many rotations, and many vectors (…, 4, 3) by one rotation each (…, 1, 4)
    assert np.allclose(rotate(yaw_to_quat(np.array([math.pi / 2])), [1.0, 0.0, 0.0]), [[0.0, 1.0, 0.0]])
    assert rotate(q[:, None, :], np.ones((100, 4, 3))).shape == (100, 4, 3)


def test_rotations_import_scipy_spatial_only_for_euler_angles():
    code = ("import sys, hwpg_cli.geometry.rotations as r; a = 'scipy.spatial' in sys.modules; "
            "R = r.rpy_to_matrix((0, 0, 1)); r.matrix_to_quat(r.quat_to_matrix(r.rpy_to_quat((1, 2, 3)))); "
            "b = 'scipy.spatial' in sys.modules; r.matrix_to_rpy(R); print(a, b, 'scipy.spatial' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "False", "True"]


def test_a_plan_and_its_validation_never_import_scipy_spatial(tmp_path):
    """Its import costs 0.12-0.37 s of CPU a process: a plan (validated) needs no Euler angles."""
    script = tmp_path / "walk.txt"
    script.write_text(":stepseq 0.0 -0.085 0.0 0.2 0.17 0.0 0.0 -0.17 0.0\n")
    code = ("import sys; from hwpg_cli.cli.main import main\n"
            f"try:\n    main(['plan', {str(script)!r}, '-o', {str(tmp_path / 'w.h5')!r}, '-q'])\n"
            "except SystemExit as e:\n    assert not e.code, e.code\n"
            "print(sorted(m for m in sys.modules if m.startswith('scipy.spatial')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[-2] == "[]"


def test_no_second_hull_or_quaternion_formula_outside_the_geometry_module():
    # the marks of a copy: a hull's own definition, the quaternion → matrix diagonal term 1 - 2(..),
    # the half angles of a quaternion built from angles; checked on the marks' own example first
    import re
    from pathlib import Path

    marks = re.compile(r"def convex_hull\(|1 - 2 \* \(|(sin|cos)\(\w+ / 2\)")
    assert all(marks.search(t) for t in ("def convex_hull(p):", "1 - 2 * (y * y + z * z)", "np.sin(yaw / 2)"))
    root = Path(__file__).resolve().parent.parent / "hwpg_cli"
    found = [f"{p.relative_to(root)}:{i}" for p in root.rglob("*.py") if p.parent.name != "geometry"
             for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if marks.search(line)]
    assert found == []


def test_samples_last_fast_paths_equal_scipys_to_rounding():
    from scipy.spatial.transform import Rotation

    from hwpg_cli.geometry.rotations import matrix_last_to_quat, yaw_pitch_to_matrix_last

    yaw, pitch = RNG.uniform(-7, 7, 500), RNG.uniform(-1.6, 1.6, 500)
    yaw[:3], pitch[:3] = (0.0, math.pi, -math.pi / 2), (0.0, math.pi / 2, -math.pi)  # exact axes too
    got = yaw_pitch_to_matrix_last(yaw, pitch)
    assert got.shape == (3, 3, 500)
    ref = Rotation.from_euler("ZY", np.column_stack((yaw, pitch))).as_matrix()  # intrinsic z then y: Rz·Ry
    assert np.abs(np.moveaxis(got, -1, 0) - ref).max() < 4e-16
    z = yaw_pitch_to_matrix_last(yaw)
    assert np.abs(np.moveaxis(z, -1, 0) - Rotation.from_euler("z", yaw[:, None]).as_matrix()).max() < 4e-16
    assert np.array_equal(z[2], [[0.0] * 500, [0.0] * 500, [1.0] * 500])  # the z axis stays exact
    assert np.array_equal(matrix_last_to_quat(got), matrix_to_quat(np.moveaxis(got, -1, 0)))
    # one angle: (3, 3) with no sample axis, as the angle's shape
    assert np.allclose(yaw_pitch_to_matrix_last(0.3, 0.2), pin.rpy.rpyToMatrix(0.0, 0.2, 0.3), atol=1e-15)


@pytest.mark.parametrize("n", [1, 10, 5000])  # scipy's per-sample and vectorised paths
def test_yaw_pitch_quaternions_written_out_are_scipys_numbers(n):
    from scipy.spatial.transform import Rotation

    yaw, pitch = RNG.uniform(-7, 7, n), RNG.uniform(-1.6, 1.6, n)
    pitch[: n // 3] = 0.0  # flat feet
    ref = Rotation.from_euler("xyz", np.column_stack((np.zeros(n), pitch, yaw))).as_quat()
    assert np.array_equal(yaw_pitch_to_quat(yaw, pitch), ref)
    assert np.array_equal(yaw_to_quat(yaw), Rotation.from_euler("z", yaw[:, None]).as_quat())


def test_written_out_conversions_are_scipys_to_rounding():
    from scipy.spatial.transform import Rotation

    q = RNG.normal(size=(3000, 4)) * RNG.uniform(0.1, 10.0, (3000, 1))  # not normalised
    ref = Rotation.from_quat(q)
    assert np.abs(quat_to_matrix(q) - ref.as_matrix()).max() < 1e-15
    R = ref.as_matrix()
    # half turns (w = 0) and axis-aligned ones: the canonical sign's ties
    R[:12] = Rotation.from_rotvec(np.pi * np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, -1, 1],
                                                    [1, -1, 1], [-1, 0, 0], [0, 0, -1], [0, 0, 0], [0, 0, 0],
                                                    [1, 0, 1], [-1, -1, -1]]) / np.array(
        [1, 1, 1, 2**0.5, 2**0.5, 3**0.5, 1, 1, 1, 1, 2**0.5, 3**0.5])[:, None]).as_matrix()
    got, want = matrix_to_quat(R), Rotation.from_matrix(R, assume_valid=True).as_quat(canonical=True)
    assert np.abs(got - want).max() < 1e-15
    rpy = RNG.uniform(-7, 7, (3000, 3))
    assert np.abs(rpy_to_quat(rpy) - Rotation.from_euler("xyz", rpy).as_quat()).max() < 1e-15
    assert np.abs(rpy_to_matrix(rpy) - Rotation.from_euler("xyz", rpy).as_matrix()).max() < 1e-15
    assert quat_to_matrix([0.0, 0.0, 0.0, 2.0]).shape == (3, 3) and matrix_to_quat(np.eye(3)).shape == (4,)
    with pytest.raises(ValueError):
        quat_to_matrix([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]])
