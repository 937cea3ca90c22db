"""The kernels' decorator, and the same kernels run by the Python interpreter.

``njit`` is numba's: a kernel module decorated with it compiles (or loads from the on-disk cache)
its functions as before. ``interpreted(module)`` executes that module's source a second time,
where ``njit`` gives each function back as written: the very same definitions, run by the
interpreter instead of machine code, without importing numba. A twin's relative imports of other
kernel modules (``from .primitives import rng_uniform``) give their twins, so a kernel and the
primitives it shares run interpreted together; ``_jit`` itself and ``layout`` (plain Python and
numpy) are shared as they are. Loading numba and its compiled kernels into a fresh process costs
about a second (numba's import, its target registries, the cache); a kernel whose whole run is a
few thousand cheap steps takes some tens of milliseconds interpreted, so a short-lived process (one
small ``shaketable estimate``) is faster without numba. Floating-point arithmetic is IEEE double in
both (numba does not reassociate or fuse without ``fastmath``, and calls the same libm), so the
results are the same bits (tests/cli/test_startup.py compares them).
"""

from __future__ import annotations

import builtins
import importlib.util
import threading
from types import ModuleType
from typing import Any, Callable

_TWIN = ":interpreted"  # suffix of an interpreted module's name (never importable by that name)
_PACKAGE = __name__.rpartition(".")[0]  # shaketable._kernels
_SHARED = (__name__, f"{_PACKAGE}.layout")  # kernel-package modules a twin imports as they are
_lock = threading.RLock()  # re-entrant: a twin's import of a sibling builds that twin under the same lock
_twins: dict[str, ModuleType] = {}


def njit(*args: Any, **options: Any) -> Any:
    """``numba.njit`` (bare or with options), except inside a module ``interpreted`` executes.

    Parameters
    ----------
    *args : callable, optional
        The function, when used bare (``@njit``).
    **options
        numba's options (``cache=True``, ``inline="always"``, ...); ignored in a twin.

    Returns
    -------
    callable
        The compiled dispatcher, the function itself in a twin, or the decorator when given options.
    """

    def decorate(fn: Callable[..., Any]) -> Any:
        if fn.__module__.endswith(_TWIN):
            return fn
        import numba

        return numba.njit(**options)(fn)

    if args and callable(args[0]) and not options:
        return decorate(args[0])
    return decorate


def _twin_import(name: str, globals: dict[str, Any] | None = None, locals: Any = None,
                 fromlist: tuple[str, ...] = (), level: int = 0) -> ModuleType:
    """``__import__`` inside a twin: a relative import of a sibling kernel module gives that module's twin."""
    if level > 0 and globals is not None:
        package = globals.get("__package__") or _PACKAGE
        target = importlib.util.resolve_name("." * level + name, package)
        if target.startswith(_PACKAGE + ".") and target not in _SHARED and fromlist:
            return interpreted(target)
    return builtins.__import__(name, globals, locals, fromlist, level)


def interpreted(module: str) -> ModuleType:
    """The kernel module named ``module``, its source executed with every ``@njit`` function left a Python function.

    Executed once per process; a twin's ``from .sibling import ...`` gives the sibling's twin.

    Parameters
    ----------
    module : str
        The kernel module's name, e.g. ``"shaketable._kernels.annealing"``.

    Returns
    -------
    module
        Its twin (named ``module + ":interpreted"``, never in ``sys.modules``).
    """
    with _lock:
        twin = _twins.get(module)
        if twin is None:
            spec = importlib.util.find_spec(module)
            assert spec is not None and spec.origin is not None, module
            twin_spec = importlib.util.spec_from_file_location(module + _TWIN, spec.origin)
            assert twin_spec is not None and twin_spec.loader is not None, module
            twin = importlib.util.module_from_spec(twin_spec)
            twin.__package__ = _PACKAGE
            twin.__dict__["__builtins__"] = dict(vars(builtins), __import__=_twin_import)
            twin_spec.loader.exec_module(twin)
            _twins[module] = twin
    return twin
