"""Every multi-column dataset names its columns (attribute ``columns``, comma-separated; docs/hdf5.md)."""

from __future__ import annotations

import shutil

import h5py
import pytest
from conftest import run_hwpg

from hwpg_cli.robot.model_files import model_file


def unnamed(path) -> list[str]:
    """Datasets with several columns (last axis) whose ``columns`` do not name each one."""
    bad = []

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and obj.ndim >= 2 and obj.shape[-1] > 1:
            cols = obj.attrs.get("columns")
            if not isinstance(cols, str) or len([c for c in cols.split(",") if c]) != obj.shape[-1]:
                bad.append(f"/{name} {obj.shape}: {cols!r}")
    with h5py.File(path) as f:
        f.visititems(visit)
    return bad


@pytest.mark.parametrize("script, extra", [("commands/talos-listing2.txt", ()),
                                           ("commands/hrp2-listing3.txt", ("--robot", "hrp2-lipm"))])
def test_every_multi_column_dataset_is_named(planned, script, extra):
    assert unnamed(planned(script, *extra)) == []


def test_joint_columns_are_the_models_components(planned, tmp_path):
    import pinocchio as pin

    path = planned("commands/talos-listing1.txt")
    model = pin.buildModelFromUrdf(str(model_file("talos_data/robots/talos_reduced.urdf")), pin.JointModelFreeFlyer())
    with h5py.File(path) as f:
        q = f["joints/q"].attrs["columns"].split(",")
        v = f["joints/v"].attrs["columns"].split(",")
        assert f["joints/a"].attrs["columns"].split(",") == v
        names = list(f["joints"].attrs["joint_names"])
        assert f["feet/left/orientation"].attrs["columns"] == "qx,qy,qz,qw"
        assert f["com/position"].attrs["columns"] == "x,y,z" and f["zmp/reference"].attrs["columns"] == "x,y"
    assert len(q) == model.nq and len(v) == model.nv == 38
    assert q[:7] == [f"root_joint_{c}" for c in ("x", "y", "z", "qx", "qy", "qz", "qw")]
    assert v[:6] == [f"root_joint_{c}" for c in ("vx", "vy", "vz", "wx", "wy", "wz")]
    assert q[7:] == v[6:] == [model.names[j] for j in range(2, model.njoints)] == names[1:]
    # hwpg validate rewrites /validation and keeps the names
    copy = tmp_path / "w.h5"
    shutil.copy(path, copy)
    r = run_hwpg("validate", copy)
    assert r.returncode in (0, 3), r.stderr
    assert unnamed(copy) == []


@pytest.mark.slow
def test_simulation_datasets_are_named(planned, tmp_path):
    out = tmp_path / "sim.h5"
    r = run_hwpg("simulate", planned("commands/talos-listing1.txt"), "-o", out, "-q")
    assert r.returncode in (0, 3), r.stderr
    assert unnamed(out) == []
    with h5py.File(out) as f:
        joints = f["simulation/joint_positions"].attrs["columns"].split(",")
        assert joints == list(f["joints"].attrs["joint_names"])[1:]
