"""Datasets stored in chunks that hwpg shuffles and deflates itself (written with ``write_direct_chunk``).

The chunks are what HDF5's own filter pipeline would store for the dataset's filters,
shuffle then deflate (``docs/hdf5.md``, Storage): each one column of at most
:data:`CHUNK_ROWS` rows, its bytes regrouped by significance (byte 0 of every value,
then byte 1, ...) and deflated into a zlib stream. Any HDF5 reader decodes them with its
standard filters. The deflate is ISA-L's (``isal``, level 1): a standard zlib stream,
about 6x cheaper than zlib's level 1 on the 60 s Talos walk for 8 % more bytes.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from isal import isal_zlib

#: a chunk holds at most this many rows of one column
CHUNK_ROWS = 32768
#: datasets of more values than this are compressed
COMPRESS_ABOVE = 256
#: datasets of at least this many rows are stored in one-column chunks (below: one chunk of all)
COLUMN_CHUNKS_FROM = 1024
#: ISA-L's deflate level (0-3; 1 costs 15 % more than 0 and saves 11 % of the bytes)
LEVEL = 1


def storage_options(values: np.ndarray) -> dict[str, Any]:
    """The h5py storage of a dataset: gzip level 1 with the shuffle filter above 256 values,
    in chunks of one column along the sample axis (of all of it below 1024 rows)."""
    if values.size <= COMPRESS_ABOVE:
        return {}
    opts: dict[str, Any] = {"compression": "gzip", "compression_opts": 1, "shuffle": True,
                            "chunks": chunk_shape(values.shape)}
    return opts


def chunk_shape(shape: tuple[int, ...]) -> tuple[int, ...]:
    """One column of at most :data:`CHUNK_ROWS` rows; the whole dataset below 1024 rows."""
    if shape[0] < COLUMN_CHUNKS_FROM:
        return shape
    return (min(shape[0], CHUNK_ROWS),) + (1,) * (len(shape) - 1)


def shuffled_deflate(block: np.ndarray) -> bytes:
    """The stored bytes of one chunk holding ``block``: HDF5's shuffle of its bytes (C order), then deflate."""
    raw = np.ascontiguousarray(block).reshape(-1)
    planes = raw.view(np.uint8).reshape(raw.size, raw.dtype.itemsize).T  # byte k of every value, k = 0, 1, ...
    return isal_zlib.compress(np.ascontiguousarray(planes).data, LEVEL)


def create_dataset(parent: Any, name: str, values: np.ndarray) -> Any:
    """Create the dataset ``name`` (no ``/``) of the h5py group ``parent`` holding ``values``, stored
    as :func:`storage_options` says and as h5py's ``create_dataset`` would; return its low-level id.

    Through h5py's low-level API: its ``create_dataset`` costs about 250 µs, this 70 µs.
    """
    from h5py import h5d, h5p, h5s, h5t

    opts = storage_options(values)
    if values.dtype.kind not in "biuf" or values.dtype.itemsize not in (1, 2, 4, 8):
        # strings, compounds, long doubles: h5py's types and HDF5's own filter pipeline
        return parent.create_dataset(name, data=values, **opts).id
    dcpl = h5p.create(h5p.DATASET_CREATE)
    if opts:
        dcpl.set_chunk(opts["chunks"])
        dcpl.set_shuffle()
        dcpl.set_deflate(opts["compression_opts"])
    dcpl.set_obj_track_times(False)
    dset = h5d.create(parent.id, name.encode(), h5t.py_create(values.dtype, logical=True),
                      h5s.create_simple(values.shape), dcpl=dcpl)
    if opts:
        write_chunks(dset, values, opts["chunks"])
    elif values.size:
        dset.write(h5s.ALL, h5s.ALL, np.ascontiguousarray(values))
    return dset


def write_chunks(dset: Any, values: np.ndarray, chunks: tuple[int, ...]) -> None:
    """Every chunk of ``values`` in the layout ``chunks`` (the whole dataset, or one column of
    ``chunks[0]`` rows), shuffled and deflated, written straight into ``dset``."""
    if chunks == values.shape:
        dset.write_direct_chunk((0,) * values.ndim, shuffled_deflate(values), filter_mask=0)
        return
    rows, n = chunks[0], values.shape[0]
    flat = np.ascontiguousarray(values).reshape(n, -1)
    offsets = list(np.ndindex(*values.shape[1:]))  # each column's index, in the order of ``flat``
    for start in range(0, n, rows):
        block = flat[start:start + rows]
        if block.shape[0] < rows:  # an edge chunk is stored whole; HDF5 never reads its rows past the end
            block = np.concatenate([block, np.zeros((rows - block.shape[0], block.shape[1]), block.dtype)])
        for offset, chunk in zip(offsets, column_chunks(block)):
            dset.write_direct_chunk((start, *offset), chunk, filter_mask=0)


def column_chunks(block: np.ndarray) -> list[bytes]:
    """The stored bytes of each column of ``block`` (rows, columns) as a chunk of its own.

    A constant column (a still joint: most of Talos' 32 in a walk) costs a cached chunk;
    the others are shuffled together in two numpy copies, then deflated one by one.
    """
    rows, size = block.shape[0], block.dtype.itemsize
    columns = np.ascontiguousarray(block.T)
    bits = columns.view(f"u{size}")  # compared bit for bit: -0.0 is not 0.0, a NaN is itself
    still = (bits == bits[:, :1]).all(axis=1)
    out = [_constant_chunk(bits[j, :1].tobytes(), rows) if still[j] else b"" for j in range(len(still))]
    moving = np.flatnonzero(~still)
    if moving.size:
        values = (columns if moving.size == len(still) else columns[moving]).view(np.uint8)
        values = values.reshape(moving.size, rows, size)
        planes = np.ascontiguousarray(values.transpose(0, 2, 1))
        for j, plane in zip(moving, planes):
            out[j] = isal_zlib.compress(plane.data, LEVEL)
    return out


@functools.lru_cache(maxsize=1024)
def _constant_chunk(value: bytes, rows: int) -> bytes:
    """The stored chunk of ``rows`` copies of the value whose bytes are ``value`` (shuffled: each byte
    ``rows`` times)."""
    return isal_zlib.compress(np.repeat(np.frombuffer(value, np.uint8), rows).data, LEVEL)
