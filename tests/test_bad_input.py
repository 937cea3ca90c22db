"""Every command against a table of bad inputs: exit 2, one line on stderr naming the problem,
no traceback, and nothing written.

Files: empty, NaN, Inf, clipped, constant, a single sample, values near float max, text in a
numeric column, not UTF-8, a directory, a symbolic-link loop, no read permission, a file that
changes while it is read. Parameters: NaN, Inf, negative, zero, near float max, not a number.
Outputs: a directory, a folder without write permission. (``batch`` reports a bad *file* as an
error row and goes on; its bad-input rows are its arguments; see tests/batch/test_batch.py.)
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from shaketable.cli import main

from ._helpers import unprivileged

FS, F0 = 1000.0, 5.0
T = np.arange(1000) / FS
SINE = 4.0 * np.sin(2 * np.pi * F0 * T) + 0.4 * np.sin(2 * np.pi * 3 * F0 * T + 0.5)


def _csv(d, name, values, times=T):
    lines = ["time,accel"] + [f"{float(t)!r},{v if isinstance(v, str) else repr(float(v))}"
                              for t, v in zip(times, values)]
    p = d / name
    p.write_text("\n".join(lines) + "\n")
    return p


def _with(values, k, text):
    out = [repr(float(v)) for v in values]
    out[k] = text
    return out


def _loop(d, name):
    a, b = d / name, d / ("other-" + name)
    os.symlink(b, a)
    os.symlink(a, b)
    return a


def _dir(d, name):
    (d / name).mkdir()
    return d / name


def _bytes(d, name, data):
    (d / name).write_bytes(data)
    return d / name


BAD_FILES = {
    "empty": (lambda d: _bytes(d, "empty.csv", b""), "empty"),
    "only a header": (lambda d: _bytes(d, "header.csv", b"time,accel\n"), "no data rows"),
    "NaN": (lambda d: _csv(d, "nan.csv", _with(SINE, 10, "nan")), "nan at line 12"),
    "Inf": (lambda d: _csv(d, "inf.csv", _with(SINE, 10, "-inf")), "inf at line 12"),
    "clipped": (lambda d: _csv(d, "clip.csv", np.clip(SINE, -3.0, 3.0)), "looks clipped"),
    "constant": (lambda d: _csv(d, "const.csv", np.full(T.size, 2.5)), "constant"),
    "single sample": (lambda d: _csv(d, "one.csv", [1.0]), "at least 2 samples"),
    "near float max": (lambda d: _csv(d, "huge.csv", SINE * 4e307), "must stay within"),
    "text in a column": (lambda d: _csv(d, "text.csv", _with(SINE, 10, "abc")), "not numeric"),
    "not UTF-8": (lambda d: _bytes(d, "latin.csv", b"time,accel\n0,\xff\xfe1\n"), "not a text file"),
    "binary .npy garbage": (lambda d: _bytes(d, "junk.npy", b"\x93NUMPY garbage"), "junk.npy"),
    "a directory": (lambda d: _dir(d, "folder.csv"), "is a directory"),
    "a symlink loop": (lambda d: _loop(d, "loop.csv"), "looping symbolic link"),
    "missing": (lambda d: d / "absent.csv", "no such file"),
    "unknown type": (lambda d: _bytes(d, "rec.xyz", b"1,2,3\n"), "unknown file type"),
}
# Problems of the file's content that listing its channels does not meet.
CONTENT_ONLY = {"clipped", "constant", "single sample", "near float max"}

FILE_COMMANDS = {
    "estimate": lambda p, d: ["estimate", p, "--f0", "5", "--plot", d / "out.png"],
    "estimate auto": lambda p, d: ["estimate", p, "--f0", "auto", "--json"],
    "track": lambda p, d: ["track", p, "--f0", "5", "--plot", d / "out.png"],
    "compare": lambda p, d: ["compare", p, "--f0", "5", "--methods", "rls,nlms"],
    "report": lambda p, d: ["report", p, "--f0", "5", "-o", d / "out.html"],
    "channels": lambda p, d: ["channels", p, "--json"],
}


def run(capsys, argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def check(code, err, match, before, folder):
    assert code == 2, err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert "Traceback" not in err and err.startswith("shaketable")
    assert match.lower() in err.lower(), err
    after = set(os.listdir(folder))
    assert after == before, f"left behind: {sorted(after - before)}"


# `channels` lists a file's channels; it does not analyse them: the content-only cases are not its to refuse.
@pytest.mark.parametrize("command, case", [(command, case) for case in sorted(BAD_FILES)
                                           for command in sorted(FILE_COMMANDS)
                                           if not (command == "channels" and case in CONTENT_ONLY)])
def test_bad_files(capsys, tmp_path, command, case):
    make, match = BAD_FILES[case]
    path = make(tmp_path)
    before = set(os.listdir(tmp_path))
    code, out, err = run(capsys, FILE_COMMANDS[command](path, tmp_path))
    check(code, err, match, before, tmp_path)


@pytest.mark.parametrize("command", sorted(FILE_COMMANDS))
def test_a_file_that_changes_while_it_is_read(capsys, tmp_path, monkeypatch, command):
    from shaketable.io import csvfile

    path = _csv(tmp_path, "growing.csv", SINE)
    real = csvfile._table

    def appending(p):
        table = real(p)
        with open(p, "a") as fh:  # the DAQ writes on while we read
            fh.write("1.0,0.5\n")
        return table

    monkeypatch.setattr(csvfile, "_table", appending)
    before = set(os.listdir(tmp_path))
    code, out, err = run(capsys, FILE_COMMANDS[command](path, tmp_path))
    check(code, err, "changed while it was read", before, tmp_path)


@pytest.mark.parametrize("command", sorted(FILE_COMMANDS))
def test_an_unreadable_file(tmp_path, command):
    folder = tmp_path / "w"
    folder.mkdir()
    path = _csv(folder, "secret.csv", SINE)
    path.chmod(0o000)
    before = set(os.listdir(folder))
    code, out, err = unprivileged(FILE_COMMANDS[command](path, folder), folder)
    check(code, err, "permission denied", before, folder)


# -- parameters ------------------------------------------------------------------------------

NUMBERS = {"NaN": "nan", "Inf": "inf", "negative": "-1", "zero": "0", "near float max": "1e308", "not a number": "abc"}

PARAMETER_COMMANDS = {
    # command line with X where the bad value goes, and what the message must name
    "simulate f0": (["simulate", "--f0", "X", "--amplitude", "4", "-o", "{d}/r.csv"], "frequency"),
    "simulate amplitude": (["simulate", "--f0", "5", "--amplitude", "X", "-o", "{d}/r.csv"], "amplitude"),
    "simulate duration": (["simulate", "--f0", "5", "--amplitude", "4", "--duration", "X", "-o", "{d}/r.csv"],
                          "duration"),
    "cancel f0": (["cancel", "--f0", "X", "--amplitude", "4", "--duration", "1"], "frequency"),
    "cancel amplitude": (["cancel", "--f0", "5", "--amplitude", "X", "--duration", "1"], "amplitude"),
    "cancel mu": (["cancel", "--f0", "5", "--amplitude", "4", "--duration", "1", "--mu", "X"], "mu"),
    "map f0": (["map", "--f0", "X", "--amplitude", "4", "-o", "{d}/m.csv"], "f0"),
    "map amplitude": (["map", "--f0", "5", "--amplitude", "X", "-o", "{d}/m.csv"], "amplitude"),
    "calibrate f0": (["calibrate", "--f0", "X", "--evaluations", "3", "-o", "{d}/p.json"], "f0"),
    "calibrate evaluations": (["calibrate", "--evaluations", "X", "-o", "{d}/p.json"], "evaluations"),
    "generate fs": (["generate", "{d}/g.csv", "--fs", "X"], "fs"),
    "generate duration": (["generate", "{d}/g.csv", "--duration", "X"], "duration"),
    "estimate f0": (["estimate", "{good}", "--f0", "X"], "f0"),
    "estimate fs": (["estimate", "{npy}", "--f0", "5", "--fs", "X"], "fs"),
    "track forgetting": (["track", "{good}", "--f0", "5", "--method", "rls", "--forgetting", "X"], "forgetting"),
    "batch f0": (["batch", "{good}", "-o", "{d}/b.csv", "--f0", "X"], "f0"),
    "batch workers": (["batch", "{good}", "-o", "{d}/b.csv", "--workers", "X"], "workers"),
    "batch timeout": (["batch", "{good}", "-o", "{d}/b.csv", "--scheduler", "tcp://127.0.0.1:1", "--timeout", "X"],
                      "timeout"),
    "reproduce seed": (["reproduce", "table2", "--seed", "X"], "seed"),
}
# Values a parameter may take (zero seeds, ...). batch: whether an f0 suits a file depends on
# that file's sampling, so a huge f0 gives an error row per file (tests/batch/test_batch.py), not exit 2.
ALLOWED = {("calibrate evaluations", "zero"), ("reproduce seed", "zero"), ("reproduce seed", "near float max"),
           ("reproduce seed", "NaN"), ("reproduce seed", "Inf"), ("batch f0", "near float max")}


@pytest.fixture
def inputs(tmp_path):
    good = _csv(tmp_path, "good.csv", SINE)
    npy = tmp_path / "good.npy"
    np.save(npy, SINE)
    return good, npy


@pytest.mark.parametrize("value", sorted(NUMBERS))
@pytest.mark.parametrize("case", sorted(PARAMETER_COMMANDS))
def test_bad_parameters(capsys, tmp_path, inputs, case, value):
    if (case, value) in ALLOWED:
        pytest.skip("a valid value for this parameter")
    good, npy = inputs
    template, name = PARAMETER_COMMANDS[case]
    argv = [NUMBERS[value] if a == "X" else a.format(d=tmp_path, good=good, npy=npy) for a in template]
    before = set(os.listdir(tmp_path))
    code, out, err = run(capsys, argv)
    check(code, err, "", before, tmp_path)
    assert name in err or "invalid" in err, err


# -- outputs ---------------------------------------------------------------------------------

OUTPUT_COMMANDS = {
    "simulate": ["simulate", "--f0", "5", "--amplitude", "4", "--duration", "1", "-o", "{out}.csv"],
    "estimate --plot": ["estimate", "{good}", "--f0", "5", "--plot", "{out}.png"],
    "report": ["report", "{good}", "--f0", "5", "-o", "{out}.html"],
    "generate": ["generate", "{out}.csv", "--duration", "0.1"],
    "calibrate": ["calibrate", "--evaluations", "2", "-o", "{out}.json"],
    "batch": ["batch", "{good}", "-o", "{out}.csv", "--workers", "1"],
    "map": ["map", "--f0", "5", "--amplitude", "4", "-o", "{out}.csv", "--workers", "1"],
}


@pytest.mark.parametrize("command", sorted(OUTPUT_COMMANDS))
def test_output_into_a_directory(capsys, tmp_path, inputs, command):
    good, _ = inputs
    argv = [a.format(out=tmp_path / "taken", good=good) for a in OUTPUT_COMMANDS[command]]
    target = next(a for a in argv if str(a).startswith(str(tmp_path / "taken")))
    os.mkdir(target)
    before = set(os.listdir(tmp_path))
    code, out, err = run(capsys, argv)
    check(code, err, "directory", before, tmp_path)


@pytest.mark.parametrize("command", sorted(OUTPUT_COMMANDS))
def test_output_into_a_folder_without_write_permission(tmp_path, inputs, command):
    good, _ = inputs
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    argv = [a.format(out=locked / "out", good=good) for a in OUTPUT_COMMANDS[command]]
    code, out, err = unprivileged(argv, locked)
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert "not writable" in err or "Permission denied" in err, err
    assert os.listdir(locked) == []
