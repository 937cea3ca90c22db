import numpy as np
import pytest

from shaketable.errors import InputFileError, MissingFileError
from shaketable.io import read_signal


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def csv_text(n=50, fs=100.0, t0=2.0, header="time,accel,force"):
    t = t0 + np.arange(n) / fs
    rows = [f"{ti:.6f},{np.sin(ti):.9f},{2 * ti:.3f}" for ti in t]
    return header + "\n" + "\n".join(rows) + "\n"


def test_csv_time_column_gives_sampling(tmp_path):
    ch = read_signal(write(tmp_path, "a.csv", csv_text()))
    assert ch.name == "accel" and ch.n_samples == 50
    assert ch.fs == pytest.approx(100.0, rel=1e-9)
    assert ch.t0 == pytest.approx(2.0)
    np.testing.assert_allclose(ch.values[:3], np.sin(2.0 + np.arange(3) / 100.0), atol=1e-8)


def test_csv_column_by_name_and_index(tmp_path):
    p = write(tmp_path, "a.csv", csv_text())
    assert read_signal(p, column="force").name == "force"
    assert read_signal(p, column=2).name == "force"
    assert read_signal(p, column="1").name == "accel"


def test_csv_without_time_needs_fs(tmp_path):
    p = write(tmp_path, "a.csv", "accel\n1\n2\n3\n")
    with pytest.raises(InputFileError, match="fs"):
        read_signal(p)
    ch = read_signal(p, fs=10.0)
    assert ch.fs == 10.0 and ch.values.tolist() == [1.0, 2.0, 3.0]


def test_csv_semicolon_and_capital_time(tmp_path):
    p = write(tmp_path, "a.csv", "Time;a\n0;1\n0.5;2\n1.0;3\n")
    ch = read_signal(p)
    assert ch.fs == pytest.approx(2.0) and ch.name == "a"


def test_csv_fs_must_agree_with_time_column(tmp_path):
    p = write(tmp_path, "a.csv", csv_text())
    with pytest.raises(InputFileError, match="disagrees"):
        read_signal(p, fs=50.0)
    assert read_signal(p, fs=100.0).fs == pytest.approx(100.0)


def test_csv_non_uniform_time(tmp_path):
    p = write(tmp_path, "a.csv", "t,a\n0,1\n0.1,2\n0.2,3\n0.35,4\n0.4,5\n")
    with pytest.raises(InputFileError, match="not uniformly spaced"):
        read_signal(p)


def test_csv_rounded_times_are_accepted(tmp_path):
    # 3 kHz written with 5 decimals: rounding moves samples by up to 1.5 % of a step.
    t = np.round(np.arange(30) / 3000.0, 5)
    p = write(tmp_path, "a.csv", "t,a\n" + "\n".join(f"{x},{np.sin(i)}" for i, x in enumerate(t)))
    assert read_signal(p).fs == pytest.approx(3000.0, rel=1e-3)


def test_csv_time_must_increase(tmp_path):
    p = write(tmp_path, "a.csv", "t,a\n0,1\n0.1,2\n0.1,3\n0.3,4\n")
    with pytest.raises(InputFileError, match="does not increase at sample 2"):
        read_signal(p)


def test_csv_dropped_sample_is_non_uniform(tmp_path):
    t = np.delete(np.arange(100) / 100.0, 60)
    p = write(tmp_path, "a.csv", "t,a\n" + "\n".join(f"{x:.6f},1" for x in t))
    with pytest.raises(InputFileError, match="not uniformly spaced"):
        read_signal(p)


def test_csv_missing_column(tmp_path):
    p = write(tmp_path, "a.csv", csv_text())
    with pytest.raises(InputFileError, match="no column named 'velocity'"):
        read_signal(p, column="velocity")
    with pytest.raises(InputFileError, match="out of range"):
        read_signal(p, column=7)


def test_csv_non_numeric_column(tmp_path):
    p = write(tmp_path, "a.csv", "t,a\n0,1\n0.1,oops\n0.2,3\n")
    with pytest.raises(InputFileError, match="column 'a' is not numeric: line 3 holds 'oops'"):
        read_signal(p)


def test_csv_time_column_is_not_a_signal(tmp_path):
    with pytest.raises(InputFileError, match="time column"):
        read_signal(write(tmp_path, "a.csv", "t\n0\n1\n"))
    with pytest.raises(InputFileError, match="time column"):
        read_signal(write(tmp_path, "b.csv", "t,a\n0,1\n1,2\n"), column="t")


@pytest.mark.parametrize("text", ["", "\n\n  \n"])
def test_empty_file(tmp_path, text):
    with pytest.raises(InputFileError, match="empty"):
        read_signal(write(tmp_path, "a.csv", text))


def test_header_only(tmp_path):
    with pytest.raises(InputFileError, match="no data rows"):
        read_signal(write(tmp_path, "a.csv", "t,a\n"))


def test_missing_file(tmp_path):
    with pytest.raises(MissingFileError, match="no such file"):
        read_signal(tmp_path / "nothing.csv")
    with pytest.raises(FileNotFoundError):
        read_signal(tmp_path / "nothing.npy")


def test_unknown_extension(tmp_path):
    with pytest.raises(InputFileError, match="unknown file type"):
        read_signal(write(tmp_path, "a.xyz", "x"))


def test_npy_1d_and_2d(tmp_path):
    p = tmp_path / "a.npy"
    np.save(p, np.arange(10.0))
    ch = read_signal(p, fs=100.0)
    assert ch.n_samples == 10 and ch.fs == 100.0
    q = tmp_path / "b.npy"
    np.save(q, np.column_stack([np.zeros(5), np.ones(5)]))
    assert read_signal(q, fs=1.0, column=1).values.tolist() == [1.0] * 5
    with pytest.raises(InputFileError, match="out of range"):
        read_signal(q, fs=1.0, column=2)


def test_npy_needs_fs(tmp_path):
    p = tmp_path / "a.npy"
    np.save(p, np.arange(10.0))
    with pytest.raises(InputFileError, match="fs"):
        read_signal(p)


def test_npy_is_loaded_without_pickle(tmp_path):
    p = tmp_path / "a.npy"
    np.save(p, np.array([{"evil": 1}, 2], dtype=object), allow_pickle=True)
    with pytest.raises(InputFileError, match="not a readable .npy"):
        read_signal(p, fs=1.0)


def test_npy_corrupt_empty_and_non_numeric(tmp_path):
    bad = write(tmp_path, "a.npy", "not numpy at all")
    with pytest.raises(InputFileError, match="not a readable"):
        read_signal(bad, fs=1.0)
    (tmp_path / "e.npy").write_bytes(b"")
    with pytest.raises(InputFileError, match="empty"):
        read_signal(tmp_path / "e.npy", fs=1.0)
    s = tmp_path / "s.npy"
    np.save(s, np.array(["a", "b"]))
    with pytest.raises(InputFileError, match="dtype"):
        read_signal(s, fs=1.0)
    z = tmp_path / "z.npy"
    np.save(z, np.zeros(0))
    with pytest.raises(InputFileError, match="no samples"):
        read_signal(z, fs=1.0)


def test_csv_default_column_skips_every_time_column(tmp_path):
    p = write(tmp_path, "a.csv", "time,t,accel\n0,0,5\n0.1,0.1,6\n0.2,0.2,7\n")
    assert read_signal(p).name == "accel"


def test_csv_duplicate_header(tmp_path):
    with pytest.raises(InputFileError, match="more than once"):
        read_signal(write(tmp_path, "a.csv", "t,a,a\n0,1,2\n1,2,3\n"))


def test_csv_line_numbers_count_blank_lines(tmp_path):
    p = write(tmp_path, "a.csv", "t,a\n\n0,1\n\n0.1,2\n0.2,x\n")
    with pytest.raises(InputFileError, match="line 6 holds 'x'"):
        read_signal(p)


def test_csv_underscored_numbers_are_not_numbers(tmp_path):
    with pytest.raises(InputFileError, match="not numeric"):
        read_signal(write(tmp_path, "a.csv", "t,a\n0,1_0\n0.1,2\n"))


def test_csv_huge_field(tmp_path):
    p = write(tmp_path, "a.csv", "time,accel\n0," + "1" * 200_000 + "\n0.001,1\n")
    with pytest.raises(InputFileError, match="line 2.*must be finite"):
        read_signal(p)


def test_table_without_header_needs_fs_and_names_columns_by_index(tmp_path):
    p = write(tmp_path, "a.txt", "1.0 2.0\n3.0 4.0\n5.0 6.0\n")
    ch = read_signal(p, fs=10.0)
    assert ch.name == "0" and ch.values.tolist() == [1.0, 3.0, 5.0]
    assert read_signal(p, fs=10.0, column=1).values.tolist() == [2.0, 4.0, 6.0]


def test_decimal_comma_semicolon_and_comments(tmp_path):
    p = write(tmp_path, "a.csv", "# DAQ export\n# channel: accel\nZeit;Beschleunigung\n"
                                 "0,000;1,5\n0,001;2,5\n0,002;3,5\n")
    ch = read_signal(p, time_column="Zeit")
    assert ch.fs == pytest.approx(1000.0) and ch.values.tolist() == [1.5, 2.5, 3.5]


def test_tsv_and_whitespace(tmp_path):
    tsv = write(tmp_path, "a.tsv", "time\taccel\n0\t1\n0.5\t2\n1.0\t3\n")
    assert read_signal(tsv).fs == pytest.approx(2.0)
    ws = write(tmp_path, "b.dat", "time   accel\n0   1\n0.5   2\n1.0   3\n")
    assert read_signal(ws).values.tolist() == [1.0, 2.0, 3.0]


def test_time_column_by_index_and_not_for_binary_files(tmp_path):
    p = write(tmp_path, "a.csv", "x,when\n1,0\n2,0.1\n3,0.2\n")
    assert read_signal(p, time_column=1).fs == pytest.approx(10.0)
    q = tmp_path / "a.npy"
    np.save(q, np.arange(5.0))
    with pytest.raises(InputFileError, match="--time-column .* applies to tables"):
        read_signal(q, fs=1.0, time_column=0)


def test_a_table_read_loads_no_other_format_module(tmp_path):
    """The other formats' readers are imported when a file of theirs is first read (io.reading.FORMATS).

    A CSV read loads none of them; a .npy read loads its module and reads it.
    """
    import subprocess
    import sys

    from shaketable.io.reading import FORMATS

    p = tmp_path / "s.csv"
    p.write_text("time,acc\n" + "".join(f"{k / 100},{np.sin(k / 5)}\n" for k in range(50)))
    np.save(tmp_path / "s.npy", np.arange(10.0))
    modules = sorted({f"shaketable.io.{m}" for m, _, _ in FORMATS.values()})
    child = (f"import sys; from shaketable.io import read_signal; read_signal({str(p)!r}); "
             f"print(sorted(m for m in {modules!r} if m in sys.modules)); "
             f"print(read_signal({str(tmp_path / 's.npy')!r}, fs=10.0).n_samples, "
             "'shaketable.io.npyfile' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "[]"
    assert out[1] == "10 True"


def test_every_format_module_has_the_functions_formats_names():
    """FORMATS (module, reader, channel-table function) names functions that exist.

    A lazy read cannot fail on a misspelt name; each reader is the one ``shaketable.io`` gives by that name.
    """
    import importlib

    import shaketable.io as io
    from shaketable.io.reading import FORMATS, READERS

    for suffix, (module, reader, table) in FORMATS.items():
        mod = importlib.import_module(f"shaketable.io.{module}")
        assert getattr(io, reader) is getattr(mod, reader)
        assert READERS[suffix].__name__ == reader
        if table is not None:
            assert callable(getattr(mod, table))


def test_estimation_does_not_import_the_batch():
    """The scheduler's address and connection live in shaketable._cluster: the estimate (which may run on a
    Dask cluster) does not import shaketable.batch, which imports the estimate (no import cycle)."""
    import subprocess
    import sys

    child = "import sys, shaketable.estimation, shaketable.longrecord; print('shaketable.batch' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", child], capture_output=True, text=True,
                          check=True).stdout.strip() == "False"
