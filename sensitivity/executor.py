"""One executor abstraction for the sweeps: local processes by default, a Dask cluster on request.

``map_unordered(fn, items)`` yields ``(index, result_or_exception)`` as runs finish, so a caller can
write each result the moment it exists; an exception (a crashed run or worker) is returned in
place of its result and never stops the others.
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import threading
import time


def _exit_with_parent(parent_pid: int):
    """Worker initializer: end this worker when the sweep that started it is gone (even after a SIGKILL
    of the sweep, which runs no cleanup), so no orphaned worker keeps computing."""
    def watch():
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            time.sleep(1.0)
    threading.Thread(target=watch, daemon=True).start()


class LocalExecutor:
    """Local worker processes (spawned, so numba and Drake state are per process)."""

    def __init__(self, workers: int | None = None):
        self.workers = workers or os.cpu_count() or 1

    def map_unordered(self, fn, items):
        import multiprocessing as mp
        if self.workers == 1:
            for i, item in enumerate(items):
                try:
                    yield i, fn(item)
                except Exception as exc:  # noqa: BLE001 - recorded with its run
                    yield i, exc
            return
        pool = cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=mp.get_context("spawn"),
                                      initializer=_exit_with_parent, initargs=(os.getpid(),))
        finished = False
        try:
            futures = {pool.submit(fn, item): i for i, item in enumerate(items)}
            for future in cf.as_completed(futures):
                i = futures[future]
                try:
                    yield i, future.result()
                except Exception as exc:  # noqa: BLE001 - a crashed worker loses its run only
                    yield i, exc
            finished = True
        finally:
            if finished:
                pool.shutdown(wait=True)
            else:
                # interrupted (Ctrl-C, SIGTERM) or abandoned: stop the workers now instead of finishing the queue
                processes = list((pool._processes or {}).values())
                pool.shutdown(wait=False, cancel_futures=True)
                for proc in processes:
                    proc.terminate()
                for proc in processes:
                    proc.join(timeout=5)


class DaskExecutor:
    """A Dask distributed cluster at ``address`` (or a ``distributed.Client``)."""

    def __init__(self, address_or_client):
        from distributed import Client
        self.client = address_or_client if isinstance(address_or_client, Client) else Client(address_or_client)

    def map_unordered(self, fn, items):
        from distributed import as_completed
        futures = self.client.map(fn, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for future in as_completed(futures):
            i = index[future.key]
            try:
                yield i, future.result()
            except Exception as exc:  # noqa: BLE001
                yield i, exc


def make_executor(scheduler: str | None = None, workers: int | None = None):
    return DaskExecutor(scheduler) if scheduler else LocalExecutor(workers)
