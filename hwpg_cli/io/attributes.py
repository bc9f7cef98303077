"""HDF5 attributes written in bulk through h5py's low-level API.

h5py's ``obj.attrs[name] = value`` guesses the type, builds two HDF5 types and a
dataspace and checks whether the attribute exists, for every attribute: about 110 µs
each, 24 ms for the ~220 attributes of a trajectory file. A new object has no
attribute yet, so :func:`set_attributes` skips that check and reuses one type per
kind of scalar; it stores exactly what h5py would (a ``str`` as a variable-length
UTF-8 string, a ``bool`` as h5py's enum, numbers as 64-bit), and hands any other
value (lists, arrays) to h5py.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

_TYPES: dict[str, tuple[Any, Any, Any]] = {}


def _types(key: str, dtype: np.dtype) -> tuple[Any, Any, Any]:
    """(file type, memory type, scalar dataspace) as h5py's ``attrs.create`` makes them for ``dtype``
    (``key`` names it: h5py's string dtype compares equal to any object dtype)."""
    if key not in _TYPES:
        from h5py import h5s, h5t

        _TYPES[key] = h5t.py_create(dtype, logical=True), h5t.py_create(dtype), h5s.create_simple(())
    return _TYPES[key]


def _scalar(value: Any) -> tuple[str, np.ndarray] | None:
    """(kind, ``value`` as the 0-d array h5py would write), or None if it is not a plain scalar."""
    import h5py

    if isinstance(value, str):
        return "str", np.array(value, dtype=h5py.string_dtype())
    if isinstance(value, bool | int | float | np.bool_ | np.integer | np.floating):
        data = np.asarray(value)
        return data.dtype.str, data
    return None


def set_attributes(obj: Any, attrs: Mapping[str, Any]) -> None:
    """Create the attributes ``attrs`` on the HDF5 object ``obj`` (a low-level group or dataset
    id), which has none of these names yet."""
    from h5py import h5a

    for name, value in attrs.items():
        scalar = _scalar(value)
        if scalar is None:
            _high_level(obj).attrs.create(name, data=value)
            continue
        ftype, mtype, space = _types(scalar[0], scalar[1].dtype)
        attr = h5a.create(obj, name.encode(), ftype, space)
        try:
            attr.write(scalar[1], mtype=mtype)
        finally:
            attr.close()


def _high_level(obj: Any) -> Any:
    import h5py

    return h5py.Dataset(obj) if isinstance(obj, h5py.h5d.DatasetID) else h5py.Group(obj)
