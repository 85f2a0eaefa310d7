"""Worker processes for trials: a spawn pool that can be stopped hard, and the
loop that survives a worker dying.

Why not a bare ProcessPoolExecutor: on Ctrl-C, or once a worker has died
inside the simulator, the trials still running must be stopped now, not
waited for, and `shutdown()` only stops workers between tasks. The executor
does not expose its worker processes, so the pool hands it (through its
`mp_context` parameter) a spawn context that names every process it starts
after the pool, and `WorkerPool.stop` terminates the live children of this
process (`multiprocessing.active_children()`) that carry the pool's name —
every worker the pool started, even one still starting up, and never a
process it did not start.

Workers are `spawn`ed (Drake is not fork-safe once it has started threads)
and ignore SIGINT: Ctrl-C is the parent's business, which cancels and stops
the pool.
"""

from __future__ import annotations

import contextlib
import itertools
import multiprocessing
import multiprocessing.context
import os
import signal
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

STOP_JOIN_TIMEOUT_S = 5.0
_POOL_NUMBERS = itertools.count(1)


class _NamingSpawnContext(multiprocessing.context.SpawnContext):
    """The spawn context (never "fork": Drake is not fork-safe), naming each
    process it starts `<pool name>-worker-<n>`."""

    def __init__(self, pool_name: str):
        super().__init__()
        self.pool_name = pool_name
        self._numbers = itertools.count(1)

    def Process(self, *args, **kwargs):  # the context API's name for it
        kwargs["name"] = f"{self.pool_name}-worker-{next(self._numbers)}"
        return multiprocessing.context.SpawnProcess(*args, **kwargs)


# How often a worker checks that the process that started it is still alive.
PARENT_WATCH_PERIOD_S = 0.5
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent(*, watch: bool = True) -> None:
    """End this process when the process that started it dies, even by
    SIGKILL (which runs no cleanup in the parent): the kernel's parent-death
    signal where there is one (Linux), and with `watch` a thread that
    watches the parent's pid everywhere (a process whose parent died is
    re-parented). `watch=False` before an exec, which no thread survives."""
    parent = os.getppid()
    with contextlib.suppress(Exception):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # it died before the signal was armed
        os._exit(1)
    if not watch:
        return

    def watch_parent():
        while os.getppid() == parent:
            time.sleep(PARENT_WATCH_PERIOD_S)
        os._exit(1)

    threading.Thread(target=watch_parent, name="catchthrow-parent-watch", daemon=True).start()


def _pool_worker_init(initializer: Callable, initargs: tuple) -> None:
    """Runs first in every worker: die with the parent, ignore Ctrl-C, then the caller's initializer."""
    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    initializer(*initargs)


class WorkerPool:
    """A spawn process pool whose workers carry its name, so that `stop` can terminate them."""

    def __init__(self, n_workers: int, initializer: Callable, initargs: tuple = ()):
        self.name = f"catchthrow-pool-{os.getpid()}-{next(_POOL_NUMBERS)}"
        self._executor = ProcessPoolExecutor(
            max_workers=n_workers,
            mp_context=_NamingSpawnContext(self.name),
            initializer=_pool_worker_init,
            initargs=(initializer, initargs),
        )

    def submit(self, fn: Callable, *args) -> Future:
        return self._executor.submit(fn, *args)

    def worker_processes(self) -> list[multiprocessing.process.BaseProcess]:
        """This pool's workers that are still alive (started ones, whether or not they have run a task)."""
        prefix = f"{self.name}-worker-"
        return [p for p in multiprocessing.active_children() if p.name.startswith(prefix)]

    def stop(self) -> None:
        """Cancel what has not started and terminate the workers (running trials are lost, by design)."""
        processes = self.worker_processes()
        self._executor.shutdown(wait=False, cancel_futures=True)
        for p in processes:
            with contextlib.suppress(Exception):
                p.terminate()
        # The executor's own manager thread joins its workers at the same time,
        # and a `join` racing it can return before the process is gone: wait
        # on `is_alive()` (a non-blocking poll of the same process) instead.
        deadline = time.monotonic() + STOP_JOIN_TIMEOUT_S
        for p in processes:
            while time.monotonic() < deadline:
                with contextlib.suppress(Exception):
                    if not p.is_alive():
                        break
                time.sleep(0.005)

    def close(self) -> None:
        """Wait for the submitted tasks and let the workers exit."""
        self._executor.shutdown(wait=True)


def _no_setup() -> None:
    pass


def run_each(fn: Callable, jobs: list[tuple], n_workers: int, *, report: Callable | None = None) -> list:
    """`fn(*job)` for each job on at most `n_workers` processes (one: here,
    in this process), the results in the jobs' order, `report(result)` on each
    as it comes in that order; on an error or an interrupt the pool's workers
    are stopped. For a few long jobs (whole runs), not for trials: a worker
    that dies is not retried (`run_pooled` does that)."""
    if n_workers < 2 or len(jobs) < 2:
        results = []
        for job in jobs:
            results.append(fn(*job))
            if report is not None:
                report(results[-1])
        return results
    pool = WorkerPool(min(n_workers, len(jobs)), _no_setup)
    results = []
    try:
        for future in [pool.submit(fn, *job) for job in jobs]:
            results.append(future.result())
            if report is not None:
                report(results[-1])
    except BaseException:
        pool.stop()
        raise
    pool.close()
    return results


def run_pooled(
    tasks: list[int],
    n_workers: int,
    task_fn: Callable,
    initializer: Callable,
    initargs: tuple,
    on_done: Callable,
    on_error: Callable[[int, BaseException | None], None],
) -> None:
    """Run `task_fn(task)` for each task on at most n_workers processes, calling
    `on_done(*result)` in the parent as each finishes.

    `on_error(task, exc)` is called instead when the result cannot be had:
    `exc` is the exception (e.g. a result that did not unpickle), or None when
    the task killed its worker. Which task killed a worker is found by re-running
    the tasks in flight at the death one at a time, each on a fresh one-worker pool
    after a death; the others are done again normally.
    """
    queue = list(tasks)
    while queue:
        broken: list[int] = []
        pool = WorkerPool(min(n_workers, len(queue)), initializer, initargs)
        try:
            in_flight: dict[Future, int] = {}
            while queue or in_flight:
                while queue and len(in_flight) < n_workers and not broken:
                    task = queue.pop(0)
                    try:
                        in_flight[pool.submit(task_fn, task)] = task
                    except BrokenProcessPool:
                        broken.append(task)
                if not in_flight:
                    break
                done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=lambda f: in_flight[f]):
                    task = in_flight.pop(fut)
                    try:
                        on_done(*fut.result())
                    except BrokenProcessPool:
                        broken.append(task)
                    except Exception as exc:  # noqa: BLE001 — e.g. a result that did not unpickle
                        on_error(task, exc)
        except BaseException:
            pool.stop()
            raise
        else:
            if broken:
                pool.stop()
            else:
                pool.close()
        # A worker died: which task did it? Re-run the affected tasks one at a
        # time on a one-worker pool (a new one after each death).
        solo = None
        try:
            for task in sorted(broken):
                solo = solo or WorkerPool(1, initializer, initargs)
                try:
                    result = solo.submit(task_fn, task).result()
                except BrokenProcessPool:
                    solo.stop()
                    solo = None
                    on_error(task, None)
                    continue
                on_done(*result)
        except BaseException:
            if solo is not None:
                solo.stop()
            raise
        if solo is not None:
            solo.close()
