"""Batches on a real Dask cluster: a ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1.

Checked against a local run of the same sweep: one sweep of 36 jobs, 24 plans that
stand and are replayed (``--simulate``) and 12 that fail, with a worker killed in the
middle of it, gives the local run's summary rows and files (bit for bit); Ctrl-C on the client,
an unreachable scheduler, the robot built once per worker. One cluster serves
every test of the module (starting one takes seconds); the walks are one or two
steps. Behind the ``dask`` marker (CI runs it; ``-m 'not dask'`` skips it).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from dask_cluster import Cluster

pytestmark = pytest.mark.dask

distributed = pytest.importorskip("distributed")

GOOD = ":stepseq 0.0 -0.085 0.0 0.2 0.17 0.0 0.0 -0.17 0.0\n"
TYPO = ":stepheigth 0.05\n" + GOOD                              # bad input: exit 2
ONE_STEP = ":stepseq 0.0 -0.085 0.0 0.2 0.17 0.0\n"                # the shortest walk to replay
#: four one-step walks (steps of 0.2, 0.15, 0.1 and 0.05 m) that Talos plans and stands
ONE_STEPS = {"one": ONE_STEP,
             **{f"one{i}": ONE_STEP.replace("0.2 0.17", f"{0.2 - 0.05 * i:g} 0.17") for i in (1, 2, 3)}}
#: a step of 0.7 m, out of Talos' reach: rejected while planning (exit 3), so no file and no replay
FAR = ":stepseq 0.0 -0.085 0.0 0.7 0.17 0.0\n"
#: attributes that say when or how fast, and HDF5's dimension-scale references (addresses in the file)
CLOCK = {"created", "wall_time", "DIMENSION_LIST", "REFERENCE_LIST"}


def hwpg(*args, cwd: Path, env: dict | None = None, **kw) -> subprocess.Popen:
    env = {k: v for k, v in (env or os.environ).items() if k not in ("HWPG_DEBUG", "HWPG_SCHEDULER")}
    return subprocess.Popen([sys.executable, "-m", "hwpg_cli", *map(str, args)], cwd=cwd, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)


def finish(proc: subprocess.Popen, timeout: float = 240) -> tuple[int, str, str]:
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("cluster"))
    try:
        c.add_worker("w1")
        c.add_worker("w2")
        c.wait_workers(2)
        yield c
    finally:
        c.stop()


@pytest.fixture
def client_dir(tmp_path):
    """The client's folder: its scripts (relative names; the workers run elsewhere) and output folders."""
    for name, text in (("a", GOOD), ("b", GOOD.replace("0.2 0.17", "0.15 0.17")), ("typo", TYPO), ("far0", FAR),
                       *ONE_STEPS.items()):
        (tmp_path / f"{name}.txt").write_text(text)
    for sub in ("local", "cluster"):
        (tmp_path / sub).mkdir()
    return tmp_path


def datasets(path: Path) -> tuple[dict, dict]:
    """Every dataset and every attribute (of the root and the groups) but the clock's."""
    data, attrs = {}, {}

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            data[name] = obj[()]
        attrs.update({f"{name}@{k}": v for k, v in obj.attrs.items() if k not in CLOCK})

    with h5py.File(path) as f:
        f.visititems(visit)
        attrs.update({k: v for k, v in f.attrs.items() if k not in CLOCK})
    return data, attrs


def same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "O" or b.dtype.kind == "O":
        return a.shape == b.shape and all(x == y for x, y in zip(a.ravel(), b.ravel()))
    return np.array_equal(a, b, equal_nan=a.dtype.kind == "f" and b.dtype.kind == "f")


def assert_same_files(local: Path, cluster: Path) -> None:
    names = sorted(p.name for p in local.glob("*.h5"))
    assert names == sorted(p.name for p in cluster.glob("*.h5"))
    assert not list(cluster.glob(".hwpg-tmp*")), "a temporary file was left behind"
    for name in names:
        (a, a_attrs), (b, b_attrs) = datasets(local / name), datasets(cluster / name)
        assert a.keys() == b.keys() and a_attrs.keys() == b_attrs.keys(), name
        assert [k for k in a if not same(a[k], b[k])] == [], name  # bit for bit
        assert [k for k in a_attrs if not same(a_attrs[k], b_attrs[k])] == [], name


#: summary fields that must not depend on where a job ran (message: its timings do; checked for failures)
STABLE = ("script", "label", "exit_code", "verdict", "samples", "validation", "simulation")


def assert_same_rows(local: Path, cluster: Path) -> list[dict]:
    a, b = json.loads(local.read_text()), json.loads(cluster.read_text())
    assert [{k: r[k] for k in STABLE} for r in a] == [{k: r[k] for k in STABLE} for r in b]
    assert [Path(r["output"]).name for r in a] == [Path(r["output"]).name for r in b]
    assert [r["message"] for r in a if r["exit_code"]] == [r["message"] for r in b if r["exit_code"]]
    return b


def test_an_unreachable_scheduler_is_one_line_and_exit_2(client_dir):
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "HWPG_SCHEDULER": f"tcp://127.0.0.1:{port}"}  # the environment variable works too
    proc = subprocess.Popen([sys.executable, "-m", "hwpg_cli", "plan", "a.txt", "b.txt", "-o", "cluster/"],
                            cwd=client_dir, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    code, out, err = finish(proc, 60)
    assert code == 2, err
    assert err.splitlines() == [f"hwpg: error: --scheduler tcp://127.0.0.1:{port}: cannot reach the Dask "
                                f"scheduler ({err.split('(', 1)[1].split(')')[0]})"]
    assert out == "" and list((client_dir / "cluster").iterdir()) == []


def test_a_local_batch_does_not_import_dask(client_dir):
    code = ("import sys\nfrom hwpg_cli.cli.main import cli\n"
            "try:\n    cli.main(['plan', 'a.txt', 'typo.txt', '-o', 'local/', '-j', '1', '-q'],\n"
            "             standalone_mode=False)\n"
            "except Exception as exc:\n    print(type(exc).__name__)\n"
            "print(sorted(m for m in ('dask', 'distributed') if m in sys.modules))\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=client_dir, capture_output=True, text=True, timeout=120)
    assert r.stdout.splitlines()[-2:] == ["BatchFailed", "[]"], r.stdout + r.stderr


def test_ctrl_c_cancels_the_remaining_jobs_and_leaves_no_file(cluster, client_dir):
    proc = hwpg("plan", "one.txt", "--sweep", "stepheight=0.02:0.09:0.01", "--simulate", "-o", "cluster/",
                "--scheduler", cluster.address, "--summary", "cluster/s.json", cwd=client_dir)
    with cluster.client() as c:
        deadline = time.monotonic() + 60
        while not any(c.processing().values()) and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(1.0)  # replays under way on both workers
        proc.send_signal(signal.SIGINT)
        code, _, err = finish(proc, 60)
        assert code == 130, err
        assert err.strip().splitlines()[-1].startswith("hwpg: interrupted")
        left = sorted(p.name for p in (client_dir / "cluster").iterdir())
        assert "s.json" not in left and not [n for n in left if n.startswith(".hwpg-tmp")]
        for name in left:  # a job that ended before Ctrl-C is a complete file
            with h5py.File(client_dir / "cluster" / name) as f:
                assert "simulation" in f
        deadline = time.monotonic() + 60  # the scheduler forgets every job (a running replay ends on its own)
        while c.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks)) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert c.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks)) == 0


def test_a_worker_killed_in_a_sweep_with_replays_loses_nothing_and_it_is_the_local_sweep(cluster, client_dir):
    from hwpg_cli.batch.work import robot_loads

    # 6 scripts x 6 = 36 jobs: the 4 one-step walks' 24 plans stand and are replayed, far0.txt's 6 are out of
    # reach, rejected while planning (no file to replay), typo.txt's 6 are bad input
    batch = ("one.txt", "far0.txt", "one1.txt", "typo.txt", "one2.txt", "one3.txt",
             "--sweep", "stepheight=0.03,0.045,0.06", "--sweep", "singlesupporttime=0.7,0.8", "--simulate")
    local = hwpg("plan", *batch, "-o", "local/", "-j", "2", "-q", "--summary", "local/s.json", cwd=client_dir)
    lc, _, lerr = finish(local)
    assert lc == 2, lerr  # bad input (typo) outranks the rejections (far)
    remote = hwpg("plan", *batch, "-o", "cluster/", "--scheduler", cluster.address,
                  "--summary", "cluster/s.json", cwd=client_dir)
    with cluster.client() as c:
        w1 = next(a for a, w in c.scheduler_info()["workers"].items() if w["name"] == "w1")
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (list((client_dir / "cluster").glob("*.h5"))
                                                   and c.processing().get(w1)):
            time.sleep(0.05)
        jobs_on_w1 = len(c.processing().get(w1, ()))
    cluster.kill("w1")  # with jobs on it, the first replayed file written
    written_before_kill = len(list((client_dir / "cluster").glob("*.h5")))
    rc, rout, rerr = finish(remote)
    assert 0 < written_before_kill < 24 and jobs_on_w1 > 0, "the worker was killed midway, with jobs"
    assert rc == 2, rerr
    rows = assert_same_rows(client_dir / "local/s.json", client_dir / "cluster/s.json")
    assert len(rows) == 36 and sum(r["exit_code"] == 0 for r in rows) == 24
    assert {r["verdict"] for r in rows} == {"ok", "rejected", "bad input"}  # failures are rows
    stood = [r for r in rows if r["simulation"]]
    # every plan made was replayed
    assert sorted(Path(r["script"]).stem for r in stood) == sorted(name for name in ONE_STEPS for _ in range(6))
    assert {r["simulation"] for r in stood} == {"stood"} and all(r["validation"] for r in stood)
    assert "simulation" in rout and "validation" in rout  # the table's columns
    assert rerr.strip().splitlines()[-1] == "hwpg: error: 12 of 36 plans failed"
    assert "\r" not in rerr and "Traceback" not in rerr  # no progress line when stderr is piped
    assert_same_files(client_dir / "local", client_dir / "cluster")
    with h5py.File(client_dir / "cluster" / "one_stepheight=0.06_singlesupporttime=0.8.h5") as f:
        assert "simulation" in f and "validation" in f
    with cluster.client() as c:
        loads = c.run(robot_loads)  # the surviving worker planned most jobs and built Talos once
    assert list(loads.values()) == [{"talos": 1}]
