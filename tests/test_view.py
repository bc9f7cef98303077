"""``hwpg view``: the page's contents, and the page itself in a real headless Chromium.

The browser test drives Debian's ``chromium`` through playwright (never
``playwright install``: the executable is the system's). Without a browser it
is skipped, unless ``HWPG_REQUIRE_BROWSER=1`` (set by ``.ci/run``) makes that a
failure.
"""

from __future__ import annotations

import io
import os
import re
import shutil

import numpy as np
import pytest
from conftest import run_hwpg

from hwpg_cli.geometry.polygons import convex_hull
from hwpg_cli.view.data import load_view_data
from hwpg_cli.view.meshes import cluster_vertices, sphere_mesh
from hwpg_cli.view.support import support_phases

LISTING1 = "commands/talos-listing1.txt"


@pytest.fixture(scope="module")
def page(planned, tmp_path_factory):
    out = tmp_path_factory.mktemp("view") / "sub" / "dir" / "walk.html"  # folders created as needed
    r = run_hwpg("view", planned(LISTING1), "-o", out)
    assert r.returncode == 0, r.stderr
    return out


def test_page_is_one_self_contained_file_under_25_mb(page):
    text = page.read_text(encoding="utf-8")
    assert page.stat().st_size <= 25e6
    # nothing to fetch: no script/link/img with a src or href, no URL but XML namespaces
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)=", text)
    urls = set(re.findall(r"https?://[\w./-]+", text))
    assert urls <= {"http://www.w3.org/1999/xhtml", "http://www.w3.org/2000/svg"}, urls


def test_summary_line_and_bad_input(planned, tmp_path):
    r = run_hwpg("view", planned(LISTING1), "-o", tmp_path / "w.html")
    assert r.returncode == 0 and re.match(r".*w\.html: \d+\.\d MB, talos-listing1\.txt on talos", r.stdout)
    bad = tmp_path / "not.h5"
    bad.write_text("hello")
    r = run_hwpg("view", bad, "-o", tmp_path / "x.html")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "x.html").exists()
    blocker = tmp_path / "file"
    blocker.write_text("")
    r = run_hwpg("view", planned(LISTING1), "-o", blocker / "x.html")
    assert r.returncode == 2 and "not a folder" in r.stderr


def test_point_mass_plan_and_obstacle(planned, tmp_path):
    # (listing 1 as printed fails zmp_support with jrl-walkgen's smoothing: exit 3 unless --lenient)
    for script, extra in (("commands/hrp2-listing1.txt", ("--robot", "hrp2-lipm", "--lenient")),
                          ("commands/talos-listing2.txt", ())):
        out = tmp_path / "p.html"
        r = run_hwpg("view", planned(script, *extra), "-o", out, "--detail", "low")
        assert r.returncode == 0, r.stderr
        text = out.read_text()
        assert ("obstacle" in text) == ("listing2" in script)


def test_vertex_clustering_keeps_the_shape():
    v, f = sphere_mesh(0.1, rings=60, segments=120)
    cell = 0.01
    v2, f2 = cluster_vertices(v, f, cell)
    assert f2.shape[0] < f.shape[0] / 4
    assert np.all((f2[:, 0] != f2[:, 1]) & (f2[:, 1] != f2[:, 2]) & (f2[:, 0] != f2[:, 2]))
    assert f2.max() < v2.shape[0]
    # every new vertex is a mean of old ones in one cell: within a cell diagonal of the sphere
    r = np.linalg.norm(v2, axis=1)
    assert np.all(np.abs(r - 0.1) <= np.sqrt(3) * cell)


def test_convex_hull_matches_scipy():
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(3)
    for _ in range(50):
        pts = rng.normal(size=(12, 2))
        hull = convex_hull(pts)
        ref = pts[ConvexHull(pts).vertices]
        assert {tuple(np.round(p, 9)) for p in hull} == {tuple(np.round(p, 9)) for p in ref}
        signed = np.sum(hull[:, 0] * np.roll(hull[:, 1], -1) - np.roll(hull[:, 0], -1) * hull[:, 1])
        assert signed > 0  # counter-clockwise


def test_support_phases_hold_the_supporting_soles(planned):
    data = load_view_data(planned(LISTING1))
    phases = support_phases(data)
    steps = int(np.sum(data.footsteps[:, 4] != 0)) - 2
    assert len(phases) == 2 * steps + 1  # double, single, double, ..., double
    for p in phases:
        k = int(np.searchsorted(data.time, (p.t_start + p.t_end) / 2))
        poly = np.array(p.polygon)
        for side in ("left", "right"):
            if data.contact[side][k]:
                x, y = data.feet[side][k, :2]
                edges = np.roll(poly, -1, axis=0) - poly
                cross = edges[:, 0] * (y - poly[:, 1]) - edges[:, 1] * (x - poly[:, 0])
                assert np.all(cross > 0)  # the sole origin is inside


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _robot_mask(pg, tau: float) -> np.ndarray:
    """Pixels that change when the robot is hidden, at animation time ``tau``."""
    from PIL import Image

    shots = []
    for visible in ("true", "false"):
        pg.evaluate(f"hwpgView.seek({tau}); hwpgView.viewer.set_property(['hwpg', 'robot'], 'visible', {visible});"
                    "hwpgView.viewer.render()")
        pg.wait_for_timeout(300)
        shots.append(np.asarray(Image.open(io.BytesIO(pg.screenshot())).convert("RGB"), float))
    return np.abs(shots[0] - shots[1]).sum(axis=2) > 30


def test_page_plays_in_headless_chromium(page):
    exe = _chromium()
    if exe is None:
        if os.environ.get("HWPG_REQUIRE_BROWSER") == "1":
            pytest.fail("HWPG_REQUIRE_BROWSER=1 but no chromium executable on PATH")
        pytest.skip("no chromium on PATH (apt-get install chromium)")
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=exe)
        pg = browser.new_page(viewport={"width": 900, "height": 650})
        errors: list[str] = []
        requests: list[str] = []
        pg.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        pg.on("pageerror", lambda e: errors.append(str(e)))
        pg.on("request", lambda r: requests.append(r.url))
        pg.goto(page.as_uri())
        pg.wait_for_function("window.hwpgView !== undefined", timeout=120_000)
        # it plays as soon as it opens
        pg.wait_for_function("hwpgView.playing() && hwpgView.time() > 0", timeout=60_000)
        duration = pg.evaluate("hwpgView.duration()")
        pg.evaluate("hwpgView.pause(); document.getElementById('hwpg-follow').checked = false;"
                    "hwpgView.resetCamera()")
        start, middle = _robot_mask(pg, 0.0), _robot_mask(pg, duration / 2)
        browser.close()
    assert not errors, errors
    assert requests == [page.as_uri()], requests  # offline: the page fetched nothing
    assert abs(duration - 9.6) < 0.05  # listing 1: 1922 samples of 5 ms
    pixels = start.shape[0] * start.shape[1]
    assert start.sum() > 0.01 * pixels and middle.sum() > 0.01 * pixels  # the robot is drawn
    # and it walked: listing 1 goes ~1 m forward (+x, to the right on screen with the default camera)
    cols = np.nonzero(start)[1].mean(), np.nonzero(middle)[1].mean()
    assert cols[1] - cols[0] > 20, cols
    assert np.sum(start & middle) < 0.8 * min(start.sum(), middle.sum())


def test_plan_does_not_import_the_viewer():
    import subprocess
    import sys

    code = ("import sys, hwpg_cli.cli.main, hwpg_cli.cli.plan; "
            "bad = [m for m in ('meshcat', 'hwpg_cli.view', 'umsgpack') if m in sys.modules]; "
            "print(bad); sys.exit(bool(bad))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout
