"""HDF5 files built in memory, then written with plain writes.

The HDF5 library does not survive every write error (on a full tmpfs ``hwpg plan``
crashed with a segfault), and a Python exception raised inside it (SIGINT or
SIGTERM in a handler) is printed and lost. So the file is built in memory (the
``core`` driver without a backing store) with signals deferred, and its image is
written by Python: a full disk is an ``OSError`` like any other, and a signal is
raised once the image is complete, before anything is renamed.
"""

from __future__ import annotations

import contextlib
import itertools
import os
from collections.abc import Iterator
from pathlib import Path

from hwpg_cli import signals
from hwpg_cli.io.atomic import write_bytes

_serial = itertools.count()


@contextlib.contextmanager
def hdf5_in_memory(destination: Path, source: Path | None = None, **kwargs) -> Iterator:
    """An h5py file in memory (empty, or a copy of ``source``); its image goes to ``destination`` at the end.

    ``kwargs`` go to ``h5py.File`` (e.g. ``track_order``) for a new file. Nothing is
    written to ``destination`` if the block raises.
    """
    import h5py

    # HDF5 knows open files by name: an image named like an open file would clash with it
    name = f"hwpg-in-memory-{os.getpid()}-{next(_serial)}.h5"
    with signals.deferred():
        if source is None:
            f = h5py.File(name, "w", driver="core", backing_store=False, **kwargs)
        else:
            fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
            fapl.set_fapl_core(backing_store=False)
            fapl.set_file_image(Path(source).read_bytes())
            f = h5py.File(h5py.h5f.open(name.encode(), h5py.h5f.ACC_RDWR, fapl=fapl))
        try:
            yield f
            signals.phase("write")  # a signal now arrives while HDF5 holds the file
            f.flush()
            image = f.id.get_file_image()
        finally:
            f.close()
    write_bytes(Path(destination), image)
