"""Where parallel work runs: the local worker processes' environment and the Dask scheduler's address.

What the batch, the long-record estimate and the trend share about running elsewhere, below all of
them: the scheduler's address check and connection (:class:`SchedulerError` when it cannot be
reached), the one-thread environment of worker processes, and what a pool worker does when it
starts. Nothing here imports an analysis, so :mod:`shaketable.estimation` can use it while
:mod:`shaketable.batch` imports the estimation (no import cycle).
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
from collections.abc import Iterator
from types import ModuleType, TracebackType
from typing import TYPE_CHECKING, Any, Literal

from .errors import InvalidParameterError

if TYPE_CHECKING:
    from distributed import Client

__all__ = ["SchedulerError", "check_address", "connect", "default_workers", "one_line", "one_thread_per_worker",
           "main_without_script", "worker_init"]


class SchedulerError(InvalidParameterError):
    """The Dask scheduler cannot be reached, or refused the work."""


def default_workers() -> int:
    """The number of cores this process may use (at least 1).

    Returns
    -------
    int
        The size of the process's CPU affinity set (Linux), else ``os.cpu_count()``.
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def one_line(exc: BaseException) -> str:
    """The first line of an exception's text (its type's name when it has none).

    Parameters
    ----------
    exc : BaseException
        The exception.

    Returns
    -------
    str
        One line for a message.
    """
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


@contextlib.contextmanager
def one_thread_per_worker() -> Iterator[None]:
    """The environment in which worker processes (and a fork server) start with one thread each.

    numpy's BLAS and numba would otherwise each take every core. Restored on the way out.

    Yields
    ------
    None
        Inside the block the thread variables are set to 1.
    """
    saved = {k: os.environ.get(k) for k in _THREAD_VARIABLES}
    os.environ.update({k: "1" for k in _THREAD_VARIABLES})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class main_without_script:  # noqa: N801 - used as a context, named as one
    """Hide ``__main__.__file__`` when it names no file (``python -`` reading stdin).

    The fork server would otherwise try to run it in every worker.
    """

    main: ModuleType | None
    file: str | None

    def __enter__(self) -> main_without_script:
        self.main = sys.modules.get("__main__")
        self.file = getattr(self.main, "__file__", None)
        if self.main is not None and self.file is not None and not os.path.isfile(self.file):
            del self.main.__file__
        else:
            self.file = None
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> Literal[False]:
        if self.file is not None and self.main is not None:
            self.main.__file__ = self.file
        return False


def worker_init(batch_pid: int | None = None) -> None:
    """Pool workers end with the batch process that made them (Linux), so a killed batch leaves no orphans.

    The workers are children of the fork server, not of the batch, so a parent-death signal
    would not fire; a daemon thread waits on a pid file descriptor of the batch instead.

    Parameters
    ----------
    batch_pid : int, optional
        The process id of the batch; None only ignores Ctrl-C.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the batch's to handle: it ends the workers
    if batch_pid is None or not hasattr(os, "pidfd_open"):
        return
    import select
    import threading

    try:
        fd = os.pidfd_open(batch_pid)
    except OSError:  # already gone
        os._exit(1)

    def watch() -> None:
        select.select([fd], [], [])
        os._exit(1)

    threading.Thread(target=watch, name="shaketable-batch-watchdog", daemon=True).start()


_ADDRESS = re.compile(r"^(tcp|tls)://\[?[A-Za-z0-9_.:-]+\]?:\d{1,5}$")


def check_address(address: str) -> str:
    """A Dask scheduler's address, checked before anything connects.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` or ``tls://HOST:PORT``.

    Returns
    -------
    str
        The address without surrounding blanks.

    Raises
    ------
    SchedulerError
        When ``address`` is not of that form.
    """
    if not isinstance(address, str) or not _ADDRESS.match(address.strip()):
        raise SchedulerError(f"scheduler {address!r} is not an address; give tcp://HOST:PORT or tls://HOST:PORT")
    return address.strip()


def connect(address: str, *, timeout: float, security: Any = None) -> Client:
    """A ``distributed.Client`` on ``address``, or a :class:`SchedulerError` within ``timeout`` seconds.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` or ``tls://HOST:PORT`` of a running scheduler.
    timeout : float
        Seconds to wait for the scheduler.
    security : distributed.Security, optional
        TLS settings; for ``tls://`` the Dask configuration's certificates when None.

    Returns
    -------
    distributed.Client
        A client that is not the default one (the caller closes it).

    Raises
    ------
    SchedulerError
        When the address is malformed, dask.distributed is missing, or the scheduler does not answer.
    """
    address = check_address(address)
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - a declared dependency
        raise SchedulerError("--scheduler needs dask.distributed: pip install 'dask[distributed]'") from None
    if address.startswith("tls://") and security is None:
        from distributed.security import Security

        security = Security()  # certificates from the Dask configuration (distributed.comm.tls.*)
    try:
        return Client(address, timeout=f"{timeout}s", security=security, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"scheduler {address} did not answer within {timeout:g} s ({one_line(exc)})") from None
    except Exception as exc:  # TLS configuration errors and the like
        raise SchedulerError(f"scheduler {address}: cannot connect ({type(exc).__name__}: {one_line(exc)})") from None
