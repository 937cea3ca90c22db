"""Fuzz the MATLAB reader on v4-v7 files (scipy.io.loadmat; HDF5 v7.3 files have their own harness)."""

from _harness import Harness, main


def seeds(folder):
    import numpy as np
    import scipy.io

    x = np.sin(np.arange(24) / 3.0)
    scipy.io.savemat(folder / "v5.mat", {"accel": x, "fs": 1000.0})
    scipy.io.savemat(folder / "v4.mat", {"accel": x, "fs": 1000.0}, format="4")
    scipy.io.savemat(folder / "v7_compressed.mat", {"accel": x, "fs": 1000.0}, do_compression=True)
    scipy.io.savemat(folder / "rows.mat", {"acc": np.vstack([x, 2 * x]).astype(np.int32), "fs": np.uint16(50)})
    scipy.io.savemat(folder / "struct_cell.mat", {"s": {"a": x[:4], "name": "run 1"},
                                                   "c": np.array([x[:3], "b"], dtype=object),
                                                   "fs": np.array([[1.0, 2.0]]), "z": x[:6] + 1j})


HARNESS = Harness(name="mat", suffix=".mat", seeds=seeds, instrument=("scipy.io.matlab",))

if __name__ == "__main__":
    main(HARNESS)
