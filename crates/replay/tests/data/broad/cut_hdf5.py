#!/usr/bin/env python3
"""Cut samples FIRST <= i < STOP of a BROAD HDF5 trial into a smaller file of the same layout.

    python3 cut_hdf5.py IN.hdf5 OUT.hdf5 FIRST STOP

Every dataset of IN keeps its name and dtype, rows FIRST..STOP of it are copied unchanged, and
it is written as in BROAD's files: one chunk, gzip level 9. The file attributes (`sampling_rate`,
`info`) are copied with their types. Object times are not stored, so the output does not depend
on the day it is made (with the same h5py/HDF5 versions).
"""
import sys

import h5py

src, dst, first, stop = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
with h5py.File(src, "r") as f, h5py.File(dst, "w") as g:
    for name, d in f.items():
        part = d[first:stop]
        g.create_dataset(
            name, data=part, dtype=d.dtype, chunks=part.shape, compression="gzip", compression_opts=9, track_times=False
        )
    for name in f.attrs:
        a = f.attrs.get_id(name)
        g.attrs.create(name, f.attrs[name], dtype=a.dtype)
