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

import multiprocessing
import os
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from types import TracebackType
from typing import TYPE_CHECKING, Literal

from .._cluster import SchedulerError, main_without_script, one_line, one_thread_per_worker, worker_init
from ..diagnostics import Diagnostic, WarningCode
from ._jobs import KINDS, Done, Job, Params, Row, run_chunk

if TYPE_CHECKING:
    from distributed import Client

CRASH = "the worker process died while analysing this job"


def chunks(jobs: list, size: int) -> list[list]:
    return [jobs[i:i + size] for i in range(0, len(jobs), size)]


def chunk_size(n_jobs: int, workers: int) -> int:
    """Big enough to amortise the hand-over, small enough to balance and to checkpoint often."""
    return max(1, min(16, n_jobs // (8 * max(workers, 1))))


def run_serial(kind: str, jobs: list[Job], params: Params, done: Done, size: int) -> None:
    for chunk in chunks(jobs, size):
        done(chunk, run_chunk(kind, chunk, params))


def run_pool(kind: str, jobs: list[Job], params: Params, done: Done, workers: int, size: int) -> list[Diagnostic]:
    """Run on ``workers`` local processes; returns warnings (a fall-back to this process)."""
    with one_thread_per_worker():
        return _run_pool(kind, jobs, params, done, workers, size)


def _run_pool(kind: str, jobs: list[Job], params: Params, done: Done, workers: int, size: int) -> list[Diagnostic]:
    """The pool loop.

    When a worker dies the pool breaks and every chunk in flight is suspect: suspects are split into single jobs and
    rerun one at a time on a fresh pool, so the job that kills its worker is found exactly; killing a lone worker makes
    it an error row.
    """
    error_row = KINDS[kind][1]
    pending = [(c, False) for c in chunks(jobs, size)]  # (chunk, suspect)
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["shaketable.batch._jobs", "shaketable.io", "shaketable.batch._preload"])
    fruitless = 0  # pools in a row that broke before finishing anything
    ever_progressed = False
    while pending:
        suspects = [p for p in pending if p[1]]
        isolated = bool(suspects)
        queue = list(reversed(suspects if isolated else pending))
        pending = [p for p in pending if not p[1]] if isolated else []
        limit = 1 if isolated else 4 * workers
        broken, progressed = False, False

        def failed(chunk: list[Job], suspect: bool) -> None:
            if isolated and ever_progressed:  # it ran alone, and killed a worker that could run others
                done(chunk, [[error_row(chunk[0], params, CRASH)]])
            elif isolated:  # no worker has finished anything yet: the pool itself may not start
                pending.append((chunk, True))
            else:
                pending.extend(([job], True) for job in chunk)

        with main_without_script(), ProcessPoolExecutor(workers, mp_context=context, initializer=worker_init,
                                                         initargs=(os.getpid(),)) as pool, _stop_on_interrupt(pool):
            running: dict[Future[list[list[Row]]], tuple[list[Job], bool]] = {}
            while queue or running:
                while queue and len(running) < limit and not broken:
                    chunk, suspect = queue.pop()
                    try:
                        running[pool.submit(run_chunk, kind, chunk, params)] = (chunk, suspect)
                    except (BrokenProcessPool, OSError):
                        queue.append((chunk, suspect))
                        broken = True
                if not running:
                    break
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in finished:
                    chunk, suspect = running.pop(future)
                    try:
                        results = future.result()
                    except BrokenProcessPool:
                        broken = True
                        failed(chunk, suspect)
                        continue
                    done(chunk, results)
                    progressed = True
                if broken:
                    break
            # Chunks never handed out wait for the next pool as they were; those in flight when
            # the pool broke either finished or failed with it.
            pending.extend(reversed(queue))
            for future, (chunk, suspect) in running.items():
                try:
                    done(chunk, future.result())
                except BrokenProcessPool:
                    failed(chunk, suspect)
        ever_progressed = ever_progressed or progressed
        if not broken:
            continue
        fruitless = 0 if progressed else fruitless + 1
        if fruitless >= 3:
            # The workers cannot even start (no fork server here, no memory, ...): finish in this process.
            rest = [job for chunk, _ in pending for job in chunk]
            run_serial(kind, rest, params, done, size)
            return [Diagnostic(WarningCode.POOL_FALLBACK, f"the {workers} worker processes could not start; the "
                               f"remaining {len(rest)} jobs ran in this process")]
    return []


class _stop_on_interrupt:
    """On Ctrl-C, end the pool's workers at once instead of waiting for their chunks.

    The workers ignore SIGINT (see ``worker_init``); what is finished is in the journal, and a rerun resumes.
    """

    def __init__(self, pool: ProcessPoolExecutor) -> None:
        self.pool = pool

    def __enter__(self) -> ProcessPoolExecutor:
        return self.pool

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> Literal[False]:
        if kind is not None and issubclass(kind, KeyboardInterrupt):
            for process in list((getattr(self.pool, "_processes", None) or {}).values()):
                process.terminate()
            self.pool.shutdown(wait=False, cancel_futures=True)
        return False


def run_dask(kind: str, jobs: list[Job], params: Params, done: Done, client: Client, size: int) -> None:
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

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
        raise SchedulerError(f"lost the Dask scheduler mid-run ({one_line(exc)}); what finished is saved, "
                             "run the same command again to complete the rest") from None

