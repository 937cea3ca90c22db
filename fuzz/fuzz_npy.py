"""Fuzz the .npy reader (numpy.load without pickle)."""

from _harness import Harness, main


def seeds(folder):
    import numpy as np

    x = np.sin(np.arange(24) / 3.0)
    np.save(folder / "f8.npy", x)
    np.save(folder / "i2_2d.npy", np.round(1000 * np.column_stack([x, 2 * x, -x])).astype(np.int16))
    np.save(folder / "f4_fortran.npy", np.asfortranarray(np.column_stack([x, x]).astype(np.float32)))
    np.save(folder / "big_endian.npy", x.astype(">f8"))
    np.save(folder / "u1.npy", np.arange(16, dtype=np.uint8))
    np.save(folder / "3d.npy", np.zeros((2, 2, 2)))
    np.save(folder / "strings.npy", np.array(["a", "b"]))
    with open(folder / "v2.npy", "wb") as f:
        np.lib.format.write_array(f, x[:8], version=(2, 0))
    with open(folder / "v3.npy", "wb") as f:
        np.lib.format.write_array(f, x[:8], version=(3, 0))


HARNESS = Harness(name="npy", suffix=".npy", seeds=seeds, instrument=("numpy.lib._format_impl", "numpy.lib.format"))

if __name__ == "__main__":
    main(HARNESS)
