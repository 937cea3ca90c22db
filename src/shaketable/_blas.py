"""Dense linear algebra on one thread.

shaketable's least-squares problems are small (a few thousand rows, a few dozen columns).
A multithreaded BLAS gains nothing on them and, when the cores are busy (a batch pool, a
test run, another program), its spinning threads make a 0.3 ms ``lstsq`` take 25 ms. The
limit applies only inside shaketable's calls and is restored on the way out.
"""

from __future__ import annotations

import contextlib

_controller = None


def single_thread() -> contextlib.AbstractContextManager[object]:
    """A context in which numpy's BLAS/LAPACK run on one thread (no-op if that cannot be set)."""
    global _controller
    try:
        if _controller is None:
            from threadpoolctl import ThreadpoolController

            _controller = ThreadpoolController()
        return _controller.limit(limits=1, user_api="blas")
    except Exception:  # noqa: BLE001 - an unknown BLAS build: run as it is
        return contextlib.nullcontext()


def all_cores() -> contextlib.AbstractContextManager[object]:
    """A context in which numpy's BLAS runs on every core.

    It holds inside :func:`single_thread` too: for the one large matrix product of a long record's block
    moments (:mod:`shaketable.blocksums`).
    """
    import os

    try:
        single_thread()  # builds the controller
        if _controller is None:
            return contextlib.nullcontext()
        return _controller.limit(limits=os.cpu_count() or 1, user_api="blas")
    except Exception:  # noqa: BLE001 - an unknown BLAS build: run as it is
        return contextlib.nullcontext()
