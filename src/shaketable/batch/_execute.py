"""Run chunks of jobs: in this process, on a local process pool, or on a Dask cluster.

Each backend calls ``done(chunk, results)`` in this process as chunks finish, in any
order; the caller records and orders them. Nothing is lost when a worker dies:

- local pool: a dead worker breaks the pool; the chunks that were running are split into
  single jobs and run again on a fresh pool; a job that kills its worker twice becomes an
  error row;
- Dask: the scheduler reruns the tasks of a lost worker elsewhere; a task that has killed
  too many workers (``KilledWorker``) becomes error rows.
"""

from __future__ import annotations

import os
import re
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from ..errors import InvalidParameterError
from ._jobs import run_chunk, worker_init

CRASH = "the worker process died while analysing this job"


class SchedulerError(InvalidParameterError):
    """The Dask scheduler cannot be reached, or refused the work."""


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def chunks(jobs: list, size: int) -> list[list]:
    return [jobs[i:i + size] for i in range(0, len(jobs), size)]


def chunk_size(n_jobs: int, workers: int) -> int:
    """Big enough to amortise the hand-over, small enough to balance and to checkpoint often."""
    return max(1, min(16, n_jobs // (8 * max(workers, 1))))


def run_serial(kind, jobs, params, done, size) -> None:
    for chunk in chunks(jobs, size):
        done(chunk, run_chunk(kind, chunk, params))


def run_pool(kind, jobs, params, done, workers: int, size: int) -> None:
    # One thread per worker: numpy's BLAS and numba would otherwise each take every core.
    saved = {k: os.environ.get(k) for k in _THREAD_VARIABLES}
    os.environ.update({k: "1" for k in _THREAD_VARIABLES})
    try:
        _run_pool(kind, jobs, params, done, workers, size)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


def _run_pool(kind, jobs, params, done, workers: int, size: int) -> None:
    import multiprocessing

    from ._jobs import KINDS

    error_row = KINDS[kind][1]
    pending = [(c, 0) for c in chunks(jobs, size)]  # (chunk, crashes so far)
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["shaketable.batch._jobs", "shaketable.estimation", "shaketable.io"])
    while pending:
        broken = False
        with ProcessPoolExecutor(workers, mp_context=context, initializer=worker_init) as pool:
            running = {}
            queue = list(reversed(pending))
            pending = []
            while queue or running:
                while queue and len(running) < 4 * workers and not broken:
                    chunk, crashes = queue.pop()
                    try:
                        running[pool.submit(run_chunk, kind, chunk, params)] = (chunk, crashes)
                    except BrokenProcessPool:
                        queue.append((chunk, crashes))
                        broken = True
                if not running:
                    break
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in finished:
                    chunk, crashes = running.pop(future)
                    try:
                        done(chunk, future.result())
                    except BrokenProcessPool:
                        broken = True
                        if len(chunk) > 1:
                            pending.extend(([job], crashes) for job in chunk)
                        elif crashes >= 2:
                            done(chunk, [[error_row(chunk[0], params, CRASH)]])
                        else:
                            pending.append((chunk, crashes + 1))
                if broken:
                    pending.extend(reversed(queue))
                    queue = []
        if not broken:
            break


_ADDRESS = re.compile(r"^(tcp|tls)://\[?[A-Za-z0-9_.:-]+\]?:\d{1,5}$")


def check_address(address: str) -> str:
    if not isinstance(address, str) or not _ADDRESS.match(address.strip()):
        raise SchedulerError(f"scheduler {address!r} is not an address; give tcp://HOST:PORT or tls://HOST:PORT")
    return address.strip()


def connect(address: str, *, timeout: float, security=None):
    """A ``distributed.Client`` on ``address``, or a :class:`SchedulerError` within ``timeout`` seconds."""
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
        raise SchedulerError(f"scheduler {address} did not answer within {timeout:g} s ({_one_line(exc)})") from None
    except Exception as exc:  # TLS configuration errors and the like
        raise SchedulerError(f"scheduler {address}: cannot connect ({type(exc).__name__}: {_one_line(exc)})") from None


def _one_line(exc) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def run_dask(kind, jobs, params, done, client, size: int) -> None:
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    from ._jobs import KINDS

    error_row = KINDS[kind][1]
    chunk_of, submitted = {}, []
    for chunk in chunks(jobs, size):
        # Jobs go as plain data; run_chunk is found by name on the worker (shaketable installed there).
        future = client.submit(run_chunk, kind, chunk, params, pure=False)
        chunk_of[future.key] = chunk
        submitted.append(future)
    pending = as_completed(submitted, loop=client.loop)
    del submitted  # as_completed holds each future until it is yielded; then it is dropped
    try:
        for future in pending:
            chunk = chunk_of[future.key]
            try:
                results = future.result()
            except KilledWorker:
                results = [[error_row(job, params, CRASH + " (Dask: KilledWorker, tried on several workers)")]
                           for job in chunk]
            done(chunk, results)
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(f"lost the Dask scheduler mid-run ({_one_line(exc)}); what finished is saved, "
                             "run the same command again to complete the rest") from None

