"""Fuzz the MATLAB v7.3 path of the .mat reader (HDF5 files, read by h5py)."""

from _harness import Harness, main

MATLAB_HEADER = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Thu Jan  1 00:00:00 2026 HDF5 schema 1.00 ."


def seeds(folder):
    import h5py
    import numpy as np

    x = np.sin(np.arange(24) / 3.0)
    with h5py.File(folder / "fs_attr.mat", "w") as f:
        f.attrs["fs"] = 1000.0
        f.create_dataset("accel", data=x)
    with h5py.File(folder / "matlab_like.mat", "w", userblock_size=512) as f:
        f.create_dataset("fs", data=np.array([[1000.0]]))
        f.create_dataset("acc", data=x[None, :])
    with open(folder / "matlab_like.mat", "r+b") as f:
        f.write(MATLAB_HEADER.ljust(116, b" ") + b"\0" * 8 + b"\x00\x02IM")


HARNESS = Harness(name="mat73", suffix=".mat", seeds=seeds, instrument=("h5py", "scipy.io.matlab"), max_len=8192)

if __name__ == "__main__":
    main(HARNESS)
