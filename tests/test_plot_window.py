"""hwpg plot: --from/--to windows every figure; leg joints named by function (by the model's axes)."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from conftest import ROOT, run_hwpg

from hwpg_cli.errors import OptionError
from hwpg_cli.plot.data import load_plot_data
from hwpg_cli.plot.joint_names import leg_joint_labels
from hwpg_cli.plot.window import time_window

LISTING1 = "commands/talos-listing1.txt"


@pytest.mark.parametrize("robot", ["g1", "romeo"])
def test_joint_functions_agree_with_the_names_of_robots_that_say_them(robot):
    spec = tomllib.loads((ROOT / "robots" / f"{robot}.toml").read_text())
    legs = {s: spec["legs"][s]["joints"] for s in ("left", "right")}
    labels = leg_joint_labels(spec["model"]["urdf"], legs)
    for name, label in labels.items():
        words = name.lower()
        for word in label.split():
            assert word in words, (name, label)  # g1's left_hip_pitch_joint, romeo's LHipPitch


def test_talos_leg_is_hip_yaw_roll_pitch_knee_ankle_pitch_roll():
    legs = {"left": [f"leg_left_{i}_joint" for i in range(1, 7)]}
    labels = leg_joint_labels("talos_data/robots/talos_reduced.urdf", legs)
    assert list(labels.values()) == ["hip yaw", "hip roll", "hip pitch", "knee", "ankle pitch", "ankle roll"]


def test_time_window_keeps_the_samples_and_footsteps_inside(planned):
    data = load_plot_data(planned(LISTING1))
    w = time_window(data, 2.0, 4.0)
    assert w.time[0] >= 2.0 - 1e-9 and w.time[-1] <= 4.0 + 1e-9 and w.n == 401  # 5 ms samples
    k = np.searchsorted(data.time, w.time[0])
    np.testing.assert_array_equal(w.com, data.com[k:k + w.n])
    assert all(v.shape[0] == w.n for v in (*w.feet.values(), *w.joints.q.values(), w.zmp_mb, w.waist))
    fs = w.footsteps
    assert 0 < fs.position.shape[0] < data.footsteps.position.shape[0]
    assert np.all(fs.t_land <= 4.0) and np.all(fs.t_liftoff >= 2.0)
    with pytest.raises(OptionError):
        time_window(data, 4.0, 2.0)
    assert time_window(data, None, None) is data


def test_plot_from_to_draws_every_figure(planned, tmp_path):
    r = run_hwpg("plot", planned(LISTING1), "-o", tmp_path, "--from", "2", "--to", "4", "-q")
    assert r.returncode == 0, r.stderr
    assert {p.stem for p in tmp_path.glob("*.png")} >= {"com_zmp_xy", "top_view", "feet", "leg_joints", "validation"}
    r = run_hwpg("plot", planned(LISTING1), "-o", tmp_path / "x", "--from", "50")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--from" in r.stderr
