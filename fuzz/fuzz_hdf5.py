"""Fuzz the HDF5 reader (h5py): datasets, fs/unit attributes, 1x1 fs datasets, matrices."""

from _harness import Harness, main


def seeds(folder):
    import h5py
    import numpy as np

    x = np.sin(np.arange(24) / 3.0)
    with h5py.File(folder / "attrs.h5", "w", libver="latest") as f:
        d = f.create_dataset("table/accel", data=x)
        d.attrs["fs"] = 1000.0
        d.attrs["unit"] = "m/s^2"
    with h5py.File(folder / "file_fs.h5", "w") as f:
        f.attrs["fs"] = 1000.0
        f.create_dataset("accel", data=x.astype(np.float32))
    with h5py.File(folder / "matrix.h5", "w") as f:
        f.create_dataset("two", data=np.column_stack([x, 2 * x]).astype(np.int16)).attrs["fs"] = 50
    with h5py.File(folder / "odd.h5", "w") as f:
        f.create_dataset("good", data=x[:8]).attrs["unit"] = np.bytes_(b"g")
        f.create_dataset("badfs", data=x[:8]).attrs["fs"] = "abc"
        f.create_dataset("fs", data=np.array([[100.0]]))


HARNESS = Harness(name="hdf5", suffix=".h5", seeds=seeds, instrument=("h5py",), max_len=8192)

if __name__ == "__main__":
    main(HARNESS)
