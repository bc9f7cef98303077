"""A Dask cluster on this machine for tests and benchmarks: a scheduler and named workers on 127.0.0.1.

Each is its own process (``dask scheduler``, ``dask worker --no-nanny``, so that
killing a worker kills it for good); :meth:`Cluster.stop` ends every one of them.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path


def dask_cli() -> str:
    exe = Path(sys.executable).with_name("dask")
    return str(exe) if exe.exists() else (shutil.which("dask") or "dask")


def worker_env() -> dict[str, str]:
    # as `hwpg` sets it for itself (cli/main.py): one BLAS thread, the same sums in the same order
    return {**os.environ, "OPENBLAS_NUM_THREADS": "1"}


class Cluster:
    """A scheduler (address in :attr:`address`) and the workers added with :meth:`add_worker`."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.file = folder / "scheduler.json"
        self.procs: dict[str, subprocess.Popen] = {}
        self.procs["scheduler"] = subprocess.Popen(
            [dask_cli(), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(self.file)], cwd=folder, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            self.address = self._wait_address()
        except BaseException:
            self.stop()
            raise

    def _wait_address(self) -> str:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if self.file.exists():
                try:
                    return json.loads(self.file.read_text())["address"]
                except (json.JSONDecodeError, KeyError):
                    pass
            time.sleep(0.1)
        raise RuntimeError("dask scheduler did not start within 60 s")

    def add_worker(self, name: str) -> None:
        """One worker process with one thread, in a folder of its own (it never sees the client's files)."""
        workdir = self.folder / name
        workdir.mkdir(exist_ok=True)
        self.procs[name] = subprocess.Popen(
            [dask_cli(), "worker", self.address, "--name", name, "--nthreads", "1", "--no-nanny",
             "--host", "127.0.0.1", "--no-dashboard", "--local-directory", str(workdir)],
            cwd=workdir, env=worker_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def client(self):
        import distributed

        return distributed.Client(self.address, timeout=30, set_as_default=False)

    def wait_workers(self, n: int) -> None:
        with self.client() as c:
            c.wait_for_workers(n, timeout=120)

    def kill(self, name: str) -> None:
        self.procs[name].send_signal(signal.SIGKILL)
        self.procs[name].wait(timeout=30)

    def stop(self) -> None:
        for proc in reversed(list(self.procs.values())):
            if proc.poll() is None:
                proc.terminate()
        for proc in self.procs.values():
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)
