"""``hwpg simulate`` through the real command line (subprocesses), on files built by trajectory_builder."""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import trajectory_builder as tb

REPO = Path(__file__).resolve().parent.parent
TALOS_MASS = 90.272192  # [kg], pinocchio's total mass of talos_reduced.urdf (checked below)


def hwpg(*args, timeout: float = 120, **kw) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "HWPG_DEBUG")}
    return subprocess.run([sys.executable, "-m", "hwpg_cli", *map(str, args)], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout, **kw)


def digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture(scope="session")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim")
    return {
        "stand": tb.build_talos(d / "stand.h5", "stand", duration=1.5),
        "push": tb.build_talos(d / "push.h5", "push", duration=1.6),
        "point_mass": tb.build_point_mass(d / "pm.h5", steps=2),
        "dir": d,
    }


@pytest.fixture(scope="session")
def stood(files):
    """The standing file simulated with -o: (result, input, output)."""
    out = files["dir"] / "stand_sim.h5"
    before = digest(files["stand"])
    r = hwpg("simulate", files["stand"], "-o", out)
    assert digest(files["stand"]) == before, "the input was modified although -o was given"
    return r, files["stand"], out


def test_talos_mass_matches_pinocchio():
    model, _, _, _ = tb.talos()
    assert sum(i.mass for i in model.inertias) == pytest.approx(TALOS_MASS, abs=1e-6)


def test_standing_stands(stood):
    r, src, out = stood
    assert r.returncode == 0, r.stderr
    assert r.stderr == "", "no progress bar or noise when stderr is not a terminal"
    assert "stood" in r.stdout and "final base error" in r.stdout and "max CoP-ZMP distance" in r.stdout
    with h5py.File(out, "r") as f:
        g = f["simulation"]
        assert g.attrs["verdict"] == "stood" and not bool(g.attrs["fell"])
        q = f["joints/q"][:]
        n = q.shape[0]
        base = g["base_position"][:]
        assert base.shape == (n, 3)
        # it stays where it was planned (independent truth: the plan's own waist)
        assert np.max(np.linalg.norm(base - q[:, :3], axis=1)) < 3e-3
        assert float(g.attrs["final_base_error"]) < 3e-3
        assert float(g.attrs["max_tilt"]) < np.radians(0.5)
        # measured whole-body CoM against pinocchio's CoM of the plan
        assert np.max(np.abs(g["com"][:] - f["com/position"][:])) < 3e-3
        # statics: the feet carry the weight, the CoP is under the CoM
        fz = g["contact_force_left"][:, 2] + g["contact_force_right"][:, 2]
        assert np.allclose(fz, TALOS_MASS * 9.81, rtol=0.03)
        cop = g["cop"][:]
        assert np.max(np.linalg.norm(cop - g["com"][:, :2], axis=1)) < 5e-3
        assert float(g.attrs["max_slip"]) < 1e-3
        quat = g["base_orientation"][:]
        assert np.allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-6)


def test_simulation_group_layout(stood):
    _, src, out = stood
    with h5py.File(src, "r") as fin, h5py.File(out, "r") as f:
        assert "simulation" not in fin
        for name in fin:  # the copy holds everything the input had
            assert name in f
        n = f["time"].shape[0]
        g = f["simulation"]
        for key in ("fell", "verdict", "pybullet_version", "time_step", "controller", "position_gain",
                    "velocity_gain", "friction", "settle_time", "final_base_error", "max_cop_zmp_distance",
                    "max_slip", "fall_height_fraction", "fall_tilt"):
            assert key in g.attrs, key
        assert g.attrs["pybullet_version"].startswith("3.")
        assert float(g.attrs["time_step"]) == pytest.approx(0.002)
        assert g.attrs["controller"] == "position"
        shapes = {"time": (n,), "base_position": (n, 3), "base_orientation": (n, 4), "com": (n, 3), "cop": (n, 2),
                  "cop_left": (n, 2), "cop_right": (n, 2), "contact_force_left": (n, 3),
                  "contact_force_right": (n, 3), "sole_left_position": (n, 3), "sole_right_position": (n, 3),
                  "slip_left": (n,), "slip_right": (n,), "tilt": (n,), "simulated": (n,)}
        for name, shape in shapes.items():
            ds = g[name]
            assert ds.shape == shape, name
            assert "units" in ds.attrs and "frame" in ds.attrs, name
            assert ds.dims[0][0].name == "/time", name
        assert g["base_orientation"].attrs["quat_order"] == "xyzw"
        assert g["contact_force_left"].attrs["units"] == "N"
        assert np.array_equal(g["time"][:], f["time"][:])
        assert g["simulated"][:].all()


def test_pushed_falls(files):
    src = files["push"]
    before = digest(src)
    out = files["dir"] / "push_sim.h5"
    r = hwpg("simulate", src, "-o", out)
    assert r.returncode == 3, r.stderr
    assert "fell" in r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hwpg: error:") and "fell" in lines[0]
    assert digest(src) == before
    with h5py.File(out, "r") as f:
        g = f["simulation"]
        assert g.attrs["verdict"] == "fell" and bool(g.attrs["fell"])
        t_fall = float(g.attrs["fell_at"])
        assert 0.2 < t_fall < 1.6
        base = g["base_position"][:]
        last = np.flatnonzero(g["simulated"][:])[-1]
        assert base[last, 2] < 0.8 * f["joints/q"][0, 2]
        # the replay stops half a second after the fall; the rest is NaN
        assert np.all(np.isnan(base[~g["simulated"][:]]))
        # the metrics leave out the fall: the samples from its detection on (half a second of falling)
        t, q, sim = f["time"][:], f["joints/q"][:], g["simulated"][:]
        before, after = sim & (t < t_fall), sim & (t >= t_fall)
        k = np.flatnonzero(before)[-1]
        assert after.sum() >= 0.4 / 0.005 and float(g.attrs["final_time"]) == pytest.approx(t[k])
        assert np.allclose(g.attrs["final_base_error_vector"], base[k] - q[k, :3], atol=1e-12)
        assert float(g.attrs["max_tilt"]) == pytest.approx(np.max(g["tilt"][:][before]))
        assert float(g.attrs["max_tilt"]) < np.radians(30)  # below the fall threshold, by definition
        fallen = np.linalg.norm(base[last] - q[last, :3])
        assert fallen > float(g.attrs["final_base_error"]) + 0.1  # the fallen pose is not the "final" error
        assert np.max(g["tilt"][:][after]) > float(g.attrs["max_tilt"])


def test_rerun_replaces_the_group(files, tmp_path):
    work = tmp_path / "stand.h5"
    work.write_bytes(files["stand"].read_bytes())
    assert hwpg("simulate", work, "-q", "--settle", "0.2").returncode == 0
    with h5py.File(work, "r") as f:
        names1 = sorted(f["simulation"])
        refs1 = len(f["time"].attrs["REFERENCE_LIST"])
        assert float(f["simulation"].attrs["settle_time"]) == pytest.approx(0.2)
    r = hwpg("simulate", work, "-q", "--settle", "0.3")
    assert r.returncode == 0 and r.stdout == "" and r.stderr == ""
    with h5py.File(work, "r") as f:
        assert sorted(f["simulation"]) == names1
        assert float(f["simulation"].attrs["settle_time"]) == pytest.approx(0.3)
        assert len(f["time"].attrs["REFERENCE_LIST"]) == refs1  # no dangling dimension-scale references
    assert not list(tmp_path.glob(".hwpg-tmp-*"))


def test_frames_and_gif(files, tmp_path):
    from PIL import Image

    src = tmp_path / "short.h5"
    tb.build_talos(src, "stand", duration=0.4)
    r = hwpg("simulate", src, "-q", "--settle", "0.1", "--frames", tmp_path / "frames", "--gif", tmp_path / "a.gif",
             "--every", "20", "--size", "160x120")
    assert r.returncode == 0, r.stderr
    frames = sorted((tmp_path / "frames").glob("frame_*.png"))
    assert len(frames) == 4  # 80 samples, every 20th
    img = np.asarray(Image.open(frames[0]).convert("RGB"), float)
    assert img.shape == (120, 160, 3) and img.std() > 10
    gif = Image.open(tmp_path / "a.gif")
    assert gif.size == (160, 120)
    total = 0  # Pillow merges identical frames into longer ones: compare durations
    for i in range(gif.n_frames):
        gif.seek(i)
        total += gif.info["duration"]
    assert total == 4 * 100  # every 20th sample of 5 ms, played in real time


def test_point_mass_plan_is_refused(files, tmp_path):
    src = files["point_mass"]
    before = digest(src)
    r = hwpg("simulate", src, "-o", tmp_path / "x.h5")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "whole-body plan" in lines[0]
    assert digest(src) == before and not (tmp_path / "x.h5").exists()


@pytest.mark.parametrize("kind", ["truncated", "corrupt", "corrupt_data", "foreign", "future", "not_hdf5", "missing"])
def test_bad_files(files, tmp_path, kind):
    src = files["stand"]
    bad = tmp_path / f"{kind}.h5"
    if kind == "truncated":
        tb.truncated_copy(src, bad)
    elif kind == "corrupt":
        tb.corrupt_copy(src, bad)
    elif kind == "corrupt_data":
        tb.corrupt_dataset_copy(src, bad, "joints/q")
    elif kind == "foreign":
        tb.foreign_file(bad)
    elif kind == "future":
        tb.future_version_copy(src, bad)
    elif kind == "not_hdf5":
        bad.write_text("not a trajectory\n")
    before = bad.read_bytes() if bad.exists() else None
    r = hwpg("simulate", bad, "-o", tmp_path / "out.h5")
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("hwpg: error:")
    assert r.stdout == ""
    assert not (tmp_path / "out.h5").exists()
    if before is not None:
        assert bad.read_bytes() == before
    assert not list(tmp_path.glob(".hwpg-tmp-*"))


@pytest.mark.parametrize("args, word", [(["--dt", "0.01"], "--dt"), (["--friction", "0"], "--friction"),
                                        (["--size", "big"], "--size"), (["--feet", "wheels"], "feet")])
def test_bad_options(files, tmp_path, args, word):
    r = hwpg("simulate", files["stand"], "-o", tmp_path / "o.h5", *args)
    assert r.returncode == 2 and word in r.stderr
    assert not (tmp_path / "o.h5").exists()


def test_interrupted_run_leaves_nothing(tmp_path):
    src = tb.build_talos(tmp_path / "long.h5", "sway", duration=6.0)
    before = digest(src)
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "HWPG_DEBUG")}
    # the slowest settings (1 ms steps, a motor on every joint: 3-6 s of replay), so that the signal
    # comes during the replay, not during the writing (which it lets finish)
    proc = subprocess.Popen([sys.executable, "-m", "hwpg_cli", "simulate", str(src), "--dt", "0.001",
                             "--still-joints", "motor"], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(2.0)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode in (143, -signal.SIGTERM, 0)
    assert digest(src) == before or proc.returncode == 0
    assert not list(tmp_path.glob(".hwpg-tmp-*"))


def test_help_and_lazy_imports():
    r = hwpg("simulate", "--help")
    assert r.returncode == 0 and "--gif" in r.stdout and "Exit codes" in r.stdout
    code = ("import sys, hwpg_cli.cli.main, hwpg_cli.cli.simulate, hwpg_cli.cli.plot; "
            "bad = [m for m in ('pybullet', 'matplotlib') if m in sys.modules]; print(bad); sys.exit(bool(bad))")
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout


def test_short_walk_stands(tmp_path):
    """Two steps planned by the builder's own preview controller (two stages) are replayed upright."""
    src = tb.build_talos_walk(tmp_path / "walk.h5", steps=2, t_start=1.6, t_end=0.8)
    r = hwpg("simulate", src, "-q")
    assert r.returncode == 0, r.stderr
    with h5py.File(src, "r") as f:
        g = f["simulation"]
        assert g.attrs["verdict"] == "stood"
        assert float(g.attrs["final_base_error"]) < 0.02
        # both feet were lifted and put down again: each carried the whole weight at some point
        for side in ("left", "right"):
            fz = g[f"contact_force_{side}"][:, 2]
            assert np.nanmin(fz) < 1.0 and np.nanmax(fz) > 0.8 * TALOS_MASS * 9.81
        assert float(g.attrs["max_slip"]) < 5e-3


def test_simulate_listing1_walk(tmp_path):
    walk = tmp_path / "walk.h5"
    r = hwpg("plan", REPO / "commands" / "talos-listing1.txt", "-o", walk, timeout=600)
    assert r.returncode == 0, r.stderr
    r = hwpg("simulate", walk, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    with h5py.File(walk, "r") as f:
        g = f["simulation"]
        assert not bool(g.attrs["fell"])
        # listing 1 as printed passes every check (tests/test_commands_dir.py): it stands within 1 cm
        assert float(g.attrs["final_base_error"]) < 0.01
        print(f"listing 1: final base error {float(g.attrs['final_base_error']) * 1e3:.1f} mm, "
              f"max CoP-ZMP {float(g.attrs['max_cop_zmp_distance']) * 1e3:.1f} mm")
