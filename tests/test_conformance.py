"""hwpg against jrl-walkgen's own reference output (StraightWalking on HRP-2, preview gains).

Tolerances are those a faithful re-implementation reaches
(shared/conformance/jrl-walkgen/README.md): the ZMP reference and the feet are
model-independent and match to the printed precision; the dump's CoM includes
jrl-walkgen's second stage on the full HRP-2 model, which a cart-table plan
cannot reproduce more closely than a few millimetres.
"""

from __future__ import annotations

import gzip

import h5py
import numpy as np
import pytest
from conftest import DATA

from hwpg_cli.com.cart_table import CartTable
from hwpg_cli.com.preview import preview_gains


@pytest.fixture(scope="module")
def dump() -> np.ndarray:
    with gzip.open(DATA / "TestKajita2003StraightWalking.datref.gz", "rt") as f:
        return np.loadtxt(f)


@pytest.fixture(scope="module")
def plan(planned):
    with h5py.File(planned("commands/hrp2-straightwalking.txt", "--robot", "hrp2-lipm", "--lenient"), "r") as f:
        yield {k: f[k][()] for k in ("time", "com/position", "com/velocity", "com/yaw", "zmp/reference",
                                     "zmp/target_waist", "feet/left/position", "feet/right/position",
                                     "feet/left/yaw", "feet/right/yaw")}


def rms(e: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(e * e, axis=0))


def test_same_rows_and_time_column(plan, dump):
    assert plan["time"].shape[0] == dump.shape[0] == 3362
    np.testing.assert_allclose(plan["time"], dump[:, 0], atol=1e-9)


def test_zmp_reference_matches(plan, dump):
    e = plan["zmp/reference"] - dump[:, 34:36]
    assert rms(e).max() <= 0.1e-3
    assert np.abs(e).max() <= 2e-3
    # in fact to the dump's printed precision (7 decimals)
    assert np.abs(e).max() <= 2e-7


@pytest.mark.parametrize("side, col", [("left", 10), ("right", 22)])
def test_feet_match(plan, dump, side, col):
    e = plan[f"feet/{side}/position"] - dump[:, col:col + 3]
    assert np.abs(e).max() <= 0.01e-3
    yaw_err = np.degrees(plan[f"feet/{side}/yaw"]) - dump[:, col + 9]
    assert np.abs(yaw_err).max() <= 1e-4


def test_com_yaw_matches(plan, dump):
    assert np.abs(np.degrees(plan["com/yaw"]) - dump[:, 4]).max() <= 1e-4


def test_com_within_reference_tolerance(plan, dump):
    e = plan["com/position"][:, :2] - dump[:, 1:3]
    assert rms(e).max() <= 5e-3
    assert np.abs(e).max() <= 10e-3
    ev = plan["com/velocity"][:, :2] - dump[:, 5:7]
    assert rms(ev).max() <= 15e-3
    assert np.abs(ev).max() <= 60e-3
    # the CoM height is the script's :comheight
    np.testing.assert_allclose(plan["com/position"][:, 2], 0.8078)


def test_preview_gains_match():
    ref = np.loadtxt(DATA / "TestRiccatiEquationWeightsWithoutInitialPose.datref")
    g = preview_gains(CartTable(0.005, 0.814, 9.8), 320)
    assert abs(g.Ks - ref[0]) / ref[0] <= 1e-5
    np.testing.assert_allclose(g.F, ref[1:], rtol=1e-5)
    assert g.F[0] == g.Ks
