"""What writing the trajectory file costs: hwpg's writer against HDF5's own filter pipeline.

    python benchmarks/hdf5_write.py                  # the 60 s straight Talos walk, 9 writes each
    python benchmarks/hdf5_write.py --seconds 600 --repeat 7

Plans the walk and validates it as ``hwpg plan`` does, then writes the same datasets and
attributes, interleaved (A, B, A, B, ...):
- ``hwpg``: ``write_trajectory`` (chunks shuffled and deflated by hwpg with ISA-L and stored with
  ``write_direct_chunk``, attributes through h5py's low-level API; docs/hdf5.md, Storage);
- ``h5py``: the same layout through h5py's ``create_dataset`` and ``attrs``, HDF5's shuffle and
  zlib deflate doing the work (how hwpg wrote its files before).
Prints the least and median process CPU of each, the ratio of the least, the file sizes and
the load average (the machine may be shared: only the least CPU is a cost, noise adds).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from plan_speed import long_walk  # noqa: E402

from hwpg_cli.io.chunk_store import storage_options  # noqa: E402
from hwpg_cli.io.columns import column_names  # noqa: E402
from hwpg_cli.io.trajectory_file import FORMAT, FORMAT_VERSION, write_trajectory  # noqa: E402


def contents(seconds: float) -> tuple:
    """(root attributes, datasets, group attributes) of the planned and validated walk."""
    from hwpg_cli.io.plan_file import plan_contents
    from hwpg_cli.language.parser import parse_text
    from hwpg_cli.pipeline import PatternGenerator
    from hwpg_cli.robot.robot_file import load_robot_spec
    from hwpg_cli.robot.walk_defaults import walk_defaults_state
    from hwpg_cli.validation import inputs_from_datasets, run_checks

    spec, text = load_robot_spec("talos"), long_walk(seconds)
    result = PatternGenerator(spec, parse_text(text, "walk.txt", state=walk_defaults_state(spec, "walk.txt"))).run()
    attrs, datasets, groups = plan_contents(result, text, "walk.txt")
    report = run_checks(*inputs_from_datasets(datasets, attrs, groups), robot=result.robot)
    datasets.update(report.datasets())
    groups.update(report.group_attrs())
    return attrs, datasets, groups


def through_h5py(path: Path, root: dict, datasets: dict, groups: dict) -> None:
    """The same file by h5py's high-level API: HDF5's filter pipeline compresses every chunk."""
    import h5py

    def put(obj, attrs: dict) -> None:
        for k, v in attrs.items():
            obj.attrs[k] = v
    with h5py.File(path, "w", track_order=True) as f:
        put(f, {"format": FORMAT, "format_version": FORMAT_VERSION, **root})
        scale = None
        for name, ds in datasets.items():
            h = f.create_dataset(name, data=ds.values, **storage_options(ds.values))
            columns = column_names(name, ds.values.shape)
            put(h, {"units": ds.units, "frame": ds.frame, **ds.attrs,
                    **({"columns": ",".join(columns)} if columns and "columns" not in ds.attrs else {})})
            if scale is None:  # "time" comes first
                scale = h
                h.make_scale("time")
            elif ds.values.ndim and ds.values.shape[0] == scale.shape[0]:
                h.dims[0].attach_scale(scale)
        for group, attrs in groups.items():
            put(f.require_group(group), attrs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0, help="length of the straight walk [s]")
    ap.add_argument("--repeat", type=int, default=9)
    args = ap.parse_args()
    root, datasets, groups = contents(args.seconds)
    assert next(iter(datasets)) == "time"
    rows, raw = datasets["time"].values.shape[0], sum(d.values.nbytes for d in datasets.values())
    writers = {"hwpg": write_trajectory, "h5py": through_h5py}
    cpu: dict[str, list[float]] = {k: [] for k in writers}
    sizes = {}
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as d:
        for _ in range(args.repeat):
            for name, write in writers.items():
                out = Path(d) / f"{name}.h5"
                t = time.process_time()
                write(out, root, datasets, groups)
                cpu[name].append(time.process_time() - t)
                sizes[name] = out.stat().st_size
    print(f"{args.seconds:g} s walk: {rows} samples, {len(datasets)} datasets, {raw / 1e6:.1f} MB of values; "
          f"{args.repeat} writes each, load average {load:.1f} -> {os.getloadavg()[0]:.1f}")
    for name, c in cpu.items():
        print(f"  {name:<5} least {min(c) * 1e3:7.1f} ms, median {statistics.median(c) * 1e3:7.1f} ms CPU, "
              f"file {sizes[name] / 1e6:.2f} MB")
    print(f"  hwpg's writer is {min(cpu['h5py']) / min(cpu['hwpg']):.2f}x cheaper (least against least)")


if __name__ == "__main__":
    main()
