"""The ``validation`` figure of ``hwpg plot``: the checks' margins over time, failing samples marked.

Independent truth: the failing samples are recomputed from the file's own
series and limits (``/validation/zmp_support`` against its threshold, ``/joints/v``
against ``/joints/limits/velocity``), and compared with what the figure drew.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from conftest import run_hwpg

from hwpg_cli.plot.data import load_plot_data
from hwpg_cli.plot.validation import FAIL_COLOR, draw_validation, read_series


@pytest.fixture(scope="module")
def failing(planned):
    return planned("commands/talos-listing1.txt", "--set", "zmpsmoothing=jrl-walkgen", "--lenient")


def _marked(ax) -> np.ndarray:
    """Times of the red markers of a panel."""
    xs = [ln.get_xdata() for ln in ax.get_lines() if ln.get_marker() == "o" and ln.get_color() == FAIL_COLOR]
    return np.concatenate(xs) if xs else np.array([])


def test_failing_samples_are_marked_where_the_check_fails(failing):
    from matplotlib.figure import Figure

    fig = Figure()
    notes = draw_validation(fig, load_plot_data(failing))
    zmp_ax, vel_ax = fig.axes[:2]
    with h5py.File(failing, "r") as f:
        t = f["time"][()]
        ds = f["validation/zmp_support"]
        bad = ds[()] < ds.attrs["threshold"]
        over = (np.abs(f["joints/v"][()][:, 6:]) > f["joints/limits/velocity"][()]).any(axis=1)
    assert bad.sum() == 10  # the 10 samples `hwpg plan` reports outside the polygon
    np.testing.assert_array_equal(_marked(zmp_ax), t[bad])
    np.testing.assert_array_equal(_marked(vel_ax), t[over])
    assert "zmp_support: 10 failing samples" in notes


def test_velocity_panel_shows_the_ratio_to_the_limit(failing):
    s = read_series(failing)
    with h5py.File(failing, "r") as f:
        v, vmax = np.abs(f["joints/v"][()][:, 6:]), f["joints/limits/velocity"][()]
        names = [n.decode() if isinstance(n, bytes) else n for n in f["joints"].attrs["joint_names"]][1:]
    j = s.names.index("leg_left_5_joint")
    k = names.index("leg_left_5_joint")
    np.testing.assert_allclose(s.ratio[:, j], v[:, k] / vmax[k])


def test_plot_command_draws_it(failing, tmp_path):
    r = run_hwpg("plot", failing, "--only", "validation", "-o", tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "validation.png").stat().st_size > 10_000
    assert "validation: zmp_support: 10 failing samples" in r.stderr


def test_point_mass_plan_gets_the_zmp_panel(planned, tmp_path):
    from matplotlib.figure import Figure

    path = planned("commands/hrp2-listing1.txt", "--robot", "hrp2-lipm", "--lenient")
    fig = Figure()
    draw_validation(fig, load_plot_data(path))
    assert len([ax for ax in fig.axes if ax.get_visible()]) == 1
