"""Files hwpg reads and writes: the HDF5 trajectory file, atomic writes, exports."""
