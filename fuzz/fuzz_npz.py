"""Fuzz the .npz reader (zip archive of .npy arrays, optional scalar fs entry)."""

from _harness import Harness, main


def seeds(folder):
    import numpy as np

    x = np.sin(np.arange(24) / 3.0)
    np.savez(folder / "two_fs.npz", accel=x, force=2 * x, fs=1000.0)
    np.savez_compressed(folder / "compressed.npz", accel=x.astype(np.float32), fs=np.int64(50))
    np.savez(folder / "matrix_no_fs.npz", block=np.column_stack([x, -x]))
    np.savez(folder / "odd.npz", fs=np.array([1.0, 2.0]), text=np.array(["a"]), scalar=np.float64(3.0), a=x[:4])


HARNESS = Harness(name="npz", suffix=".npz", seeds=seeds,
                  instrument=("numpy.lib._format_impl", "numpy.lib.format", "numpy.lib._npyio_impl", "zipfile"))

if __name__ == "__main__":
    main(HARNESS)
