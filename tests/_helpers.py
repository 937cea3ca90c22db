"""Helpers shared by several test modules."""

import os
import subprocess
import sys

import pytest


def unprivileged(argv, cwd):
    """Run the CLI without the power to ignore file permissions (root reads any file whatever its mode):
    as root, with the capabilities that override them dropped (util-linux ``setpriv``)."""
    import shutil

    prefix = []
    if os.geteuid() == 0:
        if shutil.which("setpriv") is None:
            pytest.skip("running as root without setpriv: permissions cannot be enforced")
        drop = "-dac_override,-dac_read_search"
        prefix = ["setpriv", f"--bounding-set={drop}", f"--inh-caps={drop}"]
    env = dict(os.environ, MPLCONFIGDIR=str(cwd.parent / "mpl"))
    result = subprocess.run([*prefix, sys.executable, "-m", "shaketable", *map(str, argv)], capture_output=True,
                            text=True, cwd=cwd, env=env, timeout=300)
    return result.returncode, result.stdout, result.stderr


def harmonic_lstsq(x, fs, f0, start=0):
    """Independent of the code under test: numpy's lstsq over every harmonic of ``f0`` below Nyquist (and an
    offset) on samples ``start .. start + len(x)`` of a record. Returns (amplitudes A_1..A_M, the fundamental's
    phase on the record's clock, total distortion = RMS of all but the fundamental over its RMS, peak)."""
    import math

    import numpy as np

    k = start + np.arange(len(x))
    w = 2 * np.pi * f0 * k / fs
    m = int((fs / 2 - 1e-9) // f0)
    h = np.column_stack([np.ones_like(w)] + [f(n * w) for n in range(1, m + 1) for f in (np.sin, np.cos)])
    c, *_ = np.linalg.lstsq(h, x, rcond=None)
    a = np.hypot(c[1::2], c[2::2])
    rest = x - c[0] - c[1] * np.sin(w) - c[2] * np.cos(w)
    return a, math.atan2(c[2], c[1]), float(np.sqrt(np.mean(rest**2)) / (a[0] / math.sqrt(2))), float(np.abs(x).max())
