"""The kernels' decorator, and the same kernels run by the Python interpreter.

``njit`` is numba's: a kernel module decorated with it compiles (or loads from the on-disk cache)
its functions as before. ``interpreted(module)`` executes that module's source a second time,
where ``njit`` gives each function back as written: the very same definitions, run by the
interpreter instead of machine code, without importing numba. Loading numba and its compiled
kernels into a fresh process costs about a second (numba's import, its target registries, the
cache); a kernel whose whole run is a few thousand cheap steps takes some tens of milliseconds
interpreted, so a short-lived process (one small ``shaketable estimate``) is faster without
numba. Floating-point arithmetic is IEEE double in both (numba does not reassociate or fuse
without ``fastmath``, and calls the same libm), so the results are the same bits
(tests/test_startup.py compares them).
"""

from __future__ import annotations

import importlib.util
import threading

_TWIN = ":interpreted"  # suffix of an interpreted module's name (never importable by that name)
_lock = threading.Lock()
_twins: dict = {}


def njit(*args, **options):
    """``numba.njit`` (bare or with options), except inside a module ``interpreted`` executes."""

    def decorate(fn):
        if fn.__module__.endswith(_TWIN):
            return fn
        import numba

        return numba.njit(**options)(fn)

    if args and callable(args[0]) and not options:
        return decorate(args[0])
    return decorate


def interpreted(module: str):
    """The kernel module named ``module`` (e.g. ``"shaketable._kernels.annealing"``), its source executed
    with every ``@njit`` function left a Python function; executed once per process."""
    with _lock:
        twin = _twins.get(module)
        if twin is None:
            origin = importlib.util.find_spec(module).origin
            spec = importlib.util.spec_from_file_location(module + _TWIN, origin)
            twin = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(twin)
            _twins[module] = twin
    return twin
