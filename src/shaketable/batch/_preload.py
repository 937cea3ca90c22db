"""Imported once by the local pool's fork server: every worker forked from it starts warm.

Loading numba's compiled kernels from the on-disk cache costs about a second per process;
done here, it is paid once and shared by every worker (copy on write).
"""

import numpy as np

from ..estimation import estimate


def _warm() -> None:
    t = np.arange(400) / 400.0
    a = np.sin(2 * np.pi * 5 * t) + 0.1 * np.sin(2 * np.pi * 15 * t)
    for method in ("sa", "ls"):
        estimate(a, 400.0, f0="auto", harmonics=2, method=method, seed=0)
        estimate(a, 400.0, f0=5.0, refine=True, harmonics=2, method=method, seed=0)


try:
    _warm()
except Exception:  # noqa: BLE001 - warming is an optimisation; a worker compiles on demand instead
    pass
