"""Every script in commands/ plans on its robot, and says what it shows."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from conftest import ROOT

SCRIPTS = sorted((ROOT / "commands").glob("*.txt"))


def robot_of(script) -> str:
    # The file name says the robot: hrp2-* scripts are for the point-mass HRP-2.
    return "hrp2-lipm" if script.name.startswith("hrp2-") else "talos"


def test_there_are_scripts():
    names = {s.name for s in SCRIPTS}
    assert {"hrp2-listing1.txt", "hrp2-straightwalking.txt", "talos-listing1.txt", "talos-straightwalking.txt",
            "talos-arc.txt", "talos-walkmode5.txt"} <= names


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_has_a_header_saying_what_it_shows(script):
    lines = script.read_text().splitlines()
    header = [ln for ln in lines[:15] if ln.startswith("#")]
    assert len(header) >= 3
    assert any("hwpg plan" in ln for ln in header)


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script_plans_on_its_robot(planned, script):
    robot = robot_of(script)
    path = planned(f"commands/{script.name}", "--robot", robot)
    with h5py.File(path, "r") as f:
        assert f.attrs["robot"] == robot
        assert f.attrs["script"] == script.read_text()
        n = f["time"].shape[0]
        assert n > 600
        # the walk ends standing: feet back on the ground, flat, CoM at rest
        for side in ("left", "right"):
            assert f[f"feet/{side}/contact"][-1]
            assert abs(f[f"feet/{side}/position"][-1, 2]) < 1e-12
        assert np.abs(f["com/velocity"][-1]).max() < 1e-3
        assert f.attrs["multibody"] == (robot == "talos")


def test_arc_walk_turns_thirty_degrees(planned):
    with h5py.File(planned("commands/talos-arc.txt"), "r") as f:
        np.testing.assert_allclose(np.degrees(f["feet/left/yaw"][-1]), 30.0, atol=1e-9)
        np.testing.assert_allclose(np.degrees(f["feet/right/yaw"][-1]), 30.0, atol=1e-9)
        # the feet end side by side, 2 x 0.085 apart across the final heading
        d = f["feet/left/position"][-1, :2] - f["feet/right/position"][-1, :2]
        yaw = np.radians(30.0)
        np.testing.assert_allclose(d @ [np.cos(yaw), np.sin(yaw)], 0.0, atol=1e-9)
        np.testing.assert_allclose(d @ [-np.sin(yaw), np.cos(yaw)], 0.17, atol=2e-3)


def _swings(contact: np.ndarray, T: float) -> list[tuple[float, float]]:
    """(start time, duration) of each run of samples where a foot is off the ground."""
    c = np.concatenate(([True], contact, [True]))
    starts = np.where(c[:-1] & ~c[1:])[0]
    ends = np.where(~c[:-1] & c[1:])[0]
    return [(s * T, (e - s) * T) for s, e in zip(starts, ends)]


def test_walkmode5_uses_each_steps_timing(planned):
    with h5py.File(planned("commands/talos-walkmode5.txt"), "r") as f:
        T = f.attrs["control_period"]
        swings = sorted(_swings(f["feet/left/contact"][()], T) + _swings(f["feet/right/contact"][()], T))
        starts = [s for s, _ in swings]
    # the script's tss of steps 1..6 (the first step only moves the ZMP onto the right foot)
    np.testing.assert_allclose([d for _, d in swings], [1.0, 0.9, 0.78, 0.78, 0.8, 0.8], atol=1e-9)
    # and the double support before each swing is the step's tds: gaps between swings
    gaps = np.diff(starts) - np.array([d for _, d in swings])[:-1]
    np.testing.assert_allclose(gaps, [0.1, 0.02, 0.02, 0.1, 0.1], atol=1e-9)
