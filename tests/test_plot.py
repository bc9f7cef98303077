"""``hwpg plot`` through the real command line (subprocesses), on files built by trajectory_builder."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trajectory_builder as tb

REPO = Path(__file__).resolve().parent.parent
ALL = ["com_zmp_xy", "top_view", "feet", "zmp_error", "leg_joints", "validation", "simulation"]


def hwpg(*args, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "HWPG_DEBUG")}
    env["MPLBACKEND"] = ""  # the command must choose Agg itself
    return subprocess.run([sys.executable, "-m", "hwpg_cli", *map(str, args)], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)


def assert_not_blank(png: Path, size: tuple[int, int]) -> None:
    import matplotlib.image as mpimg

    assert png.stat().st_size > 10_000
    img = mpimg.imread(png)
    assert img.shape[:2] == (size[1], size[0]), (png.name, img.shape)
    rgb = img[:, :, :3]
    assert rgb.var() > 1e-3, f"{png.name} is blank"
    assert np.mean(np.any(rgb < 0.9, axis=2)) > 0.02, f"{png.name} is almost all white"
    # colour: curves and shading, not only black text
    assert np.mean(np.ptp(rgb, axis=2) > 0.15) > 0.002, f"{png.name} has no coloured content"


@pytest.fixture(scope="session")
def walk(tmp_path_factory):
    """A two-stage Talos walk of two steps, with a /simulation group (one short replay)."""
    d = tmp_path_factory.mktemp("plot")
    src = tb.build_talos_walk(d / "walk.h5", steps=2, t_start=1.0, t_end=0.5)
    r = hwpg("simulate", src, "-q", "--settle", "0.1")
    assert r.returncode in (0, 3), r.stderr
    return src


@pytest.fixture(scope="session")
def point_mass(tmp_path_factory):
    return tb.build_point_mass(tmp_path_factory.mktemp("pm") / "pm.h5", steps=3)


def test_all_figures_of_a_walk(walk):
    r = hwpg("plot", walk)
    assert r.returncode == 0, r.stderr
    out = walk.parent / "walk_plots"
    written = [Path(line) for line in r.stdout.split()]
    assert [p.stem for p in written] == ALL
    for name in ALL:
        assert_not_blank(out / f"{name}.png", (1200, 750))
    assert "skipped" not in r.stderr


def test_dpi_and_output_folder(walk, tmp_path):
    r = hwpg("plot", walk, "-o", tmp_path / "figs", "--dpi", "50", "--only", "top_view,feet", "-q")
    assert r.returncode == 0 and r.stdout == ""
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["feet.png", "top_view.png"]
    assert_not_blank(tmp_path / "figs" / "top_view.png", (600, 375))


def test_pdf_embeds_truetype(walk, tmp_path):
    r = hwpg("plot", walk, "-o", tmp_path, "--format", "pdf", "--only", "com_zmp_xy")
    assert r.returncode == 0, r.stderr
    pdf = (tmp_path / "com_zmp_xy.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and b"/FontFile2" in pdf and b"/Type3" not in pdf


def test_svg(walk, tmp_path):
    r = hwpg("plot", walk, "-o", tmp_path, "--format", "svg", "--only", "zmp_error")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "zmp_error.svg").read_text()
    assert text.lstrip().startswith("<?xml") and "</svg>" in text


def test_point_mass_draws_what_it_has(point_mass, tmp_path):
    r = hwpg("plot", point_mass, "-o", tmp_path)
    assert r.returncode == 0, r.stderr
    assert sorted(p.stem for p in tmp_path.iterdir()) == ["com_zmp_xy", "feet", "top_view"]
    for name in ("com_zmp_xy", "feet", "top_view"):
        assert_not_blank(tmp_path / f"{name}.png", (1200, 750))
    for skipped in ("zmp_error", "leg_joints", "simulation"):
        assert f"skipped {skipped}" in r.stderr
    assert "point-mass" in r.stderr


def test_single_stage_plan_without_simulation(tmp_path):
    src = tb.build_talos(tmp_path / "sway.h5", "sway", duration=1.0, stages=1)
    r = hwpg("plot", src)
    assert r.returncode == 0, r.stderr
    assert [Path(x).stem for x in r.stdout.split()] == ALL[:-1]
    assert "skipped simulation" in r.stderr and "one-stage" in r.stderr


@pytest.mark.parametrize("kind", ["truncated", "corrupt", "corrupt_data", "foreign", "future", "not_hdf5", "missing",
                                  "directory"])
def test_bad_files_write_nothing(point_mass, tmp_path, kind):
    bad = tmp_path / f"{kind}.h5"
    if kind == "truncated":
        tb.truncated_copy(point_mass, bad, 0.7)
    elif kind == "corrupt":
        tb.corrupt_copy(point_mass, bad)
    elif kind == "corrupt_data":
        tb.corrupt_dataset_copy(point_mass, bad, "com/position")
    elif kind == "foreign":
        tb.foreign_file(bad)
    elif kind == "future":
        tb.future_version_copy(point_mass, bad)
    elif kind == "not_hdf5":
        bad.write_bytes(b"\x89PNG not an hdf5 file")
    elif kind == "directory":
        bad.mkdir()
    r = hwpg("plot", bad)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hwpg: error:") and str(bad) in lines[0]
    assert not (tmp_path / f"{kind}_plots").exists()


def test_bad_options(point_mass, tmp_path):
    r = hwpg("plot", point_mass, "--only", "nonsense", "-o", tmp_path / "x")
    assert r.returncode == 2 and "top_view" in r.stderr and not (tmp_path / "x").exists()
    (tmp_path / "afile").write_text("")
    r = hwpg("plot", point_mass, "-o", tmp_path / "afile")
    assert r.returncode == 2
    r = hwpg("plot", point_mass, "--format", "jpeg")
    assert r.returncode == 2


def test_show_without_display_still_writes(point_mass, tmp_path):
    r = hwpg("plot", point_mass, "-o", tmp_path, "--show", "--only", "feet")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "feet.png").exists() and "--show ignored" in r.stderr


def _labels(draw, data) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    try:
        draw(fig, data)
        return [h.get_label() for ax in fig.axes for h in ax.get_legend_handles_labels()[0]]
    finally:
        plt.close(fig)


def test_step_over_plan_draws_the_obstacle_in_the_top_view_and_the_foot_heights(planned):
    from hwpg_cli.geometry.polygons import convex_hull, signed_distance
    from hwpg_cli.plot.data import load_plot_data
    from hwpg_cli.plot.timeseries import draw_feet
    from hwpg_cli.plot.topview import draw_top_view

    data = load_plot_data(planned("commands/talos-listing2.txt"))
    assert data.obstacles is not None and data.obstacles.shape == (1, 8, 3)
    top = _labels(draw_top_view, data)
    assert "obstacle (0.12 m high)" in top
    heights = _labels(draw_feet, data)
    assert "obstacle top, 0.12 m" in heights and "obstacle (a sole above it)" in heights
    # the shading marks samples where a sole frame is over the box: both feet pass over it
    for side in ("left", "right"):
        assert (signed_distance(convex_hull(data.obstacles[0, :4, :2]), data.feet[side][:, :2]) >= 0).any()


def test_pbw_plan_draws_its_constraint_polygons(planned):
    from hwpg_cli.plot.data import load_plot_data
    from hwpg_cli.plot.topview import draw_top_view

    data = load_plot_data(planned("commands/talos-listing3.txt"))
    assert data.pbw_polygons and all(p.shape[0] >= 4 for p in data.pbw_polygons)
    assert "PBW constraint polygon" in _labels(draw_top_view, data)


def test_a_flat_walk_draws_no_obstacle(walk):
    from hwpg_cli.plot.data import load_plot_data
    from hwpg_cli.plot.topview import draw_top_view

    data = load_plot_data(walk)
    assert data.obstacles is None and data.pbw_polygons is None
    assert not any("obstacle" in s or "PBW" in s for s in _labels(draw_top_view, data))
