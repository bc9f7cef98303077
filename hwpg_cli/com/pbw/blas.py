"""One BLAS thread while the PBW QPs run (best effort, restored afterwards).

The receding horizon makes a few thousand products of 150×150 matrices and vectors between
solver calls. With OpenBLAS's worker threads on (the default: one per core), each product may
wake them and they then spin, waiting for the next one: measured on the 2-core CI machine
with a second process running, the QP stage of listing 3 takes 570 ms instead of 160 ms.
numpy and scipy each load their own OpenBLAS; both are set to one thread for the duration of
the stage, through OpenBLAS's own ``openblas_set_num_threads`` (what threadpoolctl does). If no
OpenBLAS is found (another BLAS, another platform) this does nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Iterator

_SUFFIXES = ("", "64_", "_64")
_PREFIXES = ("scipy_openblas", "openblas")


def _libraries() -> list[tuple]:
    """(get, set) function pairs of every OpenBLAS loaded in this process."""
    paths: list[str] = []
    try:
        with open("/proc/self/maps") as f:
            for line in f:
                p = line.split()[-1] if line.strip() else ""
                if "openblas" in p.lower() and ".so" in p and p not in paths:
                    paths.append(p)
    except OSError:
        return []
    out = []
    for p in paths:
        try:
            lib = ctypes.CDLL(p)
        except OSError:
            continue
        for pre in _PREFIXES:
            for suf in _SUFFIXES:
                get = getattr(lib, f"{pre}_get_num_threads{suf}", None)
                put = getattr(lib, f"{pre}_set_num_threads{suf}", None)
                if get is not None and put is not None:
                    get.restype = ctypes.c_int
                    put.argtypes = [ctypes.c_int]
                    out.append((get, put))
                    break
            else:
                continue
            break
    return out


@contextlib.contextmanager
def single_thread_blas() -> Iterator[None]:
    libs = _libraries()
    before = [get() for get, _ in libs]
    for _, put in libs:
        put(1)
    try:
        yield
    finally:
        for (_, put), n in zip(libs, before):
            put(n)
