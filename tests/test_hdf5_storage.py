"""The trajectory file's storage (docs/hdf5.md, Storage): chunks hwpg shuffles and deflates itself.

``write_trajectory`` writes its compressed chunks with ``write_direct_chunk`` and its
attributes through h5py's low-level API. The truth it must match is what h5py's
high-level API and HDF5's own shuffle and deflate filters store for the same
datasets and attributes: the same values bit for bit, dtypes, chunks, filters,
attribute types and order, dimension scales. And every stored chunk must inflate
with Python's own zlib (not ISA-L, which wrote it) into HDF5's shuffled bytes.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import h5py
import numpy as np
import pytest

from hwpg_cli.io.chunk_store import CHUNK_ROWS, storage_options
from hwpg_cli.io.columns import column_names
from hwpg_cli.io.trajectory_file import Dataset, write_trajectory

ROOT_ATTRS = {"hwpg_version": "0.1.0", "robot": "talos", "script": ":stepseq 0 0 0\n", "multibody": True,
              "control_period": 0.005, "stages": 2, "unicode": "µ — ✓", "empty": "", "np_float": np.float64(1.5),
              "np_bool": np.bool_(False), "np_int": np.int32(-3)}


def _contents(n: int) -> tuple[dict, dict[str, Dataset], dict]:
    """Datasets of every kind a trajectory file holds, ``n`` samples."""
    rng = np.random.default_rng(n)
    t = np.arange(1, n + 1) * 0.005
    smooth = np.cumsum(rng.normal(size=(n, 3)), axis=0) * 1e-3
    still = np.empty((n, 5))
    still[:, 0] = 0.0
    still[:, 1] = -0.0
    still[:, 2] = 0.25
    still[:, 3] = np.nan
    still[:, 4] = 0.0
    still[n // 2, 4] = -0.0  # equal to 0.0, not the same bits: not a constant column
    datasets = {
        "time": Dataset(t, "s"),
        "com/position": Dataset(smooth, "m", "world"),
        "joints/q": Dataset(np.hstack([smooth, still, np.sin(t)[:, None]]), "m, rad", "world",
                            joint_names=["root_joint", "a", "b"], quat_order="xyzw",
                            columns=",".join(f"c{i}" for i in range(9))),
        "feet/left/contact": Dataset(np.arange(n) % 7 < 3, "", ""),
        "feet/left/orientation": Dataset(np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)), "", "world", quat_order="xyzw"),
        "pbw/polygon_index": Dataset(np.arange(n) // 97, "", ""),
        "validation/foot_clearance": Dataset(rng.random((n, 2)).astype(np.float32), "m", "", status="pass",
                                             passed=True, value=0.01, threshold=0.0, comparison=">="),
        "validation/self_collision_exact": Dataset(rng.random(n) < 0.2, "", ""),
        "obstacles/corners": Dataset(rng.random((n, 2, 3)), "m", "world"),
        "footsteps/side": Dataset(np.array([1, -1, 1], dtype=np.int8), "", ""),
        "footsteps/position": Dataset(rng.random((300, 3)), "m", "world"),
        "pbw/polygons": Dataset(rng.random((40, 8, 2)), "m", "world"),
        "step_over/search": Dataset(np.zeros((0, 3)), "m, m, ", ""),
        "joints/limits/lower": Dataset(-np.ones(32), "rad", ""),
        "simulation/complex": Dataset(np.exp(1j * t), "", ""),  # not stored by hwpg's chunks: HDF5's pipeline
        "step_over/labels": Dataset(np.array([b"lead", b"trail"]), "", ""),
    }
    groups = {"footsteps": {"sole_xmin": -0.1, "sole_xmax": 0.13},
              "joints": {"joint_names": ["root_joint", "a", "b"], "legs": '{"left": ["a"]}'},
              "validation": {"passed": True, "n_checks": 8, "checks": "[]"}}
    return ROOT_ATTRS, datasets, groups


def _reference(path: Path, root: dict, datasets: dict[str, Dataset], groups: dict) -> None:
    """The same file through h5py's high-level API and HDF5's own filter pipeline."""
    with h5py.File(path, "w", track_order=True) as f:
        f.attrs["format"], f.attrs["format_version"] = "hwpg-trajectory", 1
        for k, v in root.items():
            f.attrs[k] = v
        n = datasets["time"].values.shape[0]
        tds = f.create_dataset("time", data=datasets["time"].values, **storage_options(datasets["time"].values))
        tds.attrs["units"], tds.attrs["frame"] = "s", ""
        tds.make_scale("time")
        for name, ds in datasets.items():
            if name == "time":
                continue
            h = f.create_dataset(name, data=ds.values, **storage_options(ds.values))
            h.attrs["units"], h.attrs["frame"] = ds.units, ds.frame
            for k, v in ds.attrs.items():
                h.attrs[k] = v
            columns = column_names(name, ds.values.shape)
            if columns and "columns" not in ds.attrs:
                h.attrs["columns"] = ",".join(columns)
            if ds.values.ndim >= 1 and ds.values.shape[0] == n:
                h.dims[0].attach_scale(tds)
        for group, attrs in groups.items():
            for k, v in attrs.items():
                f.require_group(group).attrs[k] = v


def _attributes(obj) -> list[tuple]:
    out = []
    for k in obj.attrs:
        if k in ("DIMENSION_LIST", "REFERENCE_LIST"):  # object references: compared as scale names below
            continue
        a = obj.attrs.get_id(k)
        out.append((k, a.shape, repr(obj.attrs[k]), a.get_type()))
    return out


def _objects(f: h5py.File) -> dict:
    found: dict = {}

    def visit(name: str, obj) -> None:  # a value returned would stop the visit
        found[name] = obj
    f.visititems(visit)
    assert len(found) > 20
    return found


def _assert_same_file(mine: Path, ref: Path) -> None:
    with h5py.File(mine, "r") as a, h5py.File(ref, "r") as b:
        assert _attributes(a) == _attributes(b)
        oa, ob = _objects(a), _objects(b)
        assert list(oa) == list(ob)
        for name, x in oa.items():
            y = ob[name]
            assert type(x) is type(y), name
            assert _attributes(x) == _attributes(y), name
            if isinstance(x, h5py.Dataset):
                assert (x.shape, x.dtype, x.chunks, x.compression, x.compression_opts, x.shuffle) == \
                       (y.shape, y.dtype, y.chunks, y.compression, y.compression_opts, y.shuffle), name
                assert x.id.get_type() == y.id.get_type(), name
                assert x[()].tobytes() == y[()].tobytes(), name  # bit for bit: NaN, -0.0
                scales = [[s.name for s in d.dims[0].values()] if d.ndim else [] for d in (x, y)]
                assert scales[0] == scales[1], name


@pytest.mark.parametrize("n", [500, 1024, 1500, 2 * CHUNK_ROWS, 2 * CHUNK_ROWS + 5])
def test_same_file_as_hdf5s_own_filters(tmp_path, n):
    contents = _contents(n)
    write_trajectory(tmp_path / "mine.h5", *contents)
    _reference(tmp_path / "ref.h5", *contents)
    _assert_same_file(tmp_path / "mine.h5", tmp_path / "ref.h5")


def test_chunks_inflate_with_pythons_zlib(tmp_path):
    """Each stored chunk is a zlib stream of HDF5's shuffle: byte k of every value, k = 0, 1, ..."""
    n = CHUNK_ROWS + 7
    root, datasets, groups = _contents(n)
    write_trajectory(tmp_path / "mine.h5", root, datasets, groups)
    checked = 0
    with h5py.File(tmp_path / "mine.h5", "r") as f:
        for name, ds in datasets.items():
            h = f[name]
            if h.chunks is None:
                assert h.compression is None and ds.values.size <= 256, name
                continue
            values = ds.values
            for index in range(h.id.get_num_chunks()):
                info = h.id.get_chunk_info(index)
                mask, stored = h.id.read_direct_chunk(info.chunk_offset)
                assert mask == 0, name  # both filters applied
                region = tuple(slice(o, o + c) for o, c in zip(info.chunk_offset, h.chunks))
                expected = np.zeros(h.chunks, values.dtype)
                part = values[region]
                expected[tuple(slice(0, s) for s in part.shape)] = part  # an edge chunk is padded
                size = values.dtype.itemsize
                planes = np.frombuffer(zlib.decompress(stored), np.uint8).reshape(size, -1)
                assert planes.T.tobytes() == expected.tobytes(), (name, info.chunk_offset)
                checked += 1
    assert checked > 40


def test_storage_is_the_documented_one():
    """docs/hdf5.md: above 256 values shuffle + gzip 1; 1024 rows or more: one column, at most 32 768 rows."""
    assert storage_options(np.zeros(256)) == {}
    opts = storage_options(np.zeros((12162, 39)))
    assert (opts["compression"], opts["compression_opts"], opts["shuffle"]) == ("gzip", 1, True)
    assert opts["chunks"] == (12162, 1)
    assert storage_options(np.zeros((121620, 2, 3)))["chunks"] == (32768, 1, 1)
    assert storage_options(np.zeros((300, 8, 2)))["chunks"] == (300, 8, 2)
    text = (Path(__file__).resolve().parents[1] / "docs" / "hdf5.md").read_text()
    assert "at most 32 768 rows" in text and "more than 256 values" in text


def test_a_planned_and_validated_walk_is_the_same_file(tmp_path, monkeypatch):
    """What ``hwpg plan`` writes for a real plan (validation included) against the reference writer."""
    from hwpg_cli.io import trajectory_file
    from hwpg_cli.planning import plan_one
    from hwpg_cli.robot.robot_file import load_robot_spec

    written = []
    real = trajectory_file.write_trajectory

    def capture(path, *contents):
        written.append(contents)
        real(path, *contents)
    monkeypatch.setattr(trajectory_file, "write_trajectory", capture)
    script = tmp_path / "walk.txt"
    script.write_text(":stepseq 0.0 -0.085 0.0 0.2 0.17 0.0 0.0 -0.17 0.0\n")
    plan_one(script, tmp_path / "walk.h5", load_robot_spec("talos"), ())
    assert len(written) == 1 and "validation/self_collision" in written[0][1]
    _reference(tmp_path / "ref.h5", *written[0])
    _assert_same_file(tmp_path / "walk.h5", tmp_path / "ref.h5")
