"""Fuzz read_csv with the ``column``, ``time_column`` and ``fs`` options: the first three bytes of
an input choose them, the rest is the file."""

from _harness import Harness, check_channel, main
from fuzz_csv import SEEDS

COLUMNS = [None, 0, 1, 2, 3, -1, 99, "0", "1", "a", "accel", "t", "time", "Time", "Zeit", "x", "", " a"]
TIME_COLUMNS = [None, None, None, 0, 1, 2, -1, 7, "t", "time", "Time", "Zeit", "a", "x", "1", ""]
FS = [None, None, 100.0, 1000.0, 2.0, 1e-3, 1e12]


def split(data: bytes):
    head = data[:3].ljust(3, b"\0")
    options = (COLUMNS[head[0] % len(COLUMNS)], TIME_COLUMNS[head[1] % len(TIME_COLUMNS)], FS[head[2] % len(FS)])
    return options, data[3:]


def seeds(folder):
    # Each table with a few option prefixes: defaults, by name, by index with fs.
    prefixes = [bytes([0, 0, 0]), bytes([10, 8, 0]), bytes([2, 3, 2]), bytes([1, 9, 3]), bytes([0, 11, 0])]
    for name, text in SEEDS.items():
        for k, prefix in enumerate(prefixes):
            (folder / f"{k}-{name}").write_bytes(prefix + text.encode("utf-8"))


def calls(path, options):
    from shaketable.io import read_signal

    column, time_column, fs = options
    return [("read_signal(column, time_column, fs)",
             lambda: check_channel(read_signal(path, column=column, time_column=time_column, fs=fs), path))]


HARNESS = Harness(name="csv_options", suffix=".csv", seeds=seeds, calls=calls, split=split)

if __name__ == "__main__":
    main(HARNESS)
