"""One executor abstraction for parallel work: local processes by default, a Dask cluster on request.

``map_unordered(fn, items)`` yields ``(index, result_or_exception)`` as runs finish, so a caller can
write each result the moment it exists; an exception (a crashed run or worker) is returned in
place of its result and never stops the others. The sensitivity sweeps map their cases through
it; the optimiser's campaign maps its (launch time, seed) runs through it and its batch-fitness
evaluator (nasp_drake.campaign.dask_bfe) sends population chunks to the same Dask client.

A scheduler is named by its address (``tcp://host:8786``, a running ``dask scheduler``) or as
``local:N`` (a LocalCluster of N single-threaded worker processes on this machine).
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import os
import re
import signal
import threading
import time


def _exit_with_parent(parent_pid: int):
    """Worker initializer: end this worker when the process that started it is gone (even after a SIGKILL
    of the parent, which runs no cleanup), so no orphaned worker keeps computing."""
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
    """A Dask distributed cluster at ``address`` (``local:N`` starts a LocalCluster), or a ``distributed.Client``."""

    def __init__(self, address_or_client):
        from distributed import Client
        self.cluster, self.numba_threads = None, None
        if isinstance(address_or_client, Client):
            self.client = address_or_client
        else:
            self.client, self.cluster, self.numba_threads = connect(address_or_client)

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

    def close(self, abort=False):
        """Close the client (and the LocalCluster this executor started). With ``abort`` (Ctrl-C) the
        LocalCluster's worker processes are stopped first, in the middle of their tasks, and the shutdown is
        silent: a task that stops there loses only its unfinished work (every run checkpoints each generation)."""
        if abort:
            logging.getLogger("distributed").setLevel(logging.CRITICAL)
            if self.cluster is not None:
                import multiprocessing as mp
                for proc in mp.active_children():
                    if proc.name.startswith("Dask Worker process"):
                        proc.kill()
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


_LOCAL = re.compile(r"^local:(\d+)$")
_ADDRESS = re.compile(r"^(tcp|tls|ucx|inproc|ws|wss)://\S+$|^[\w.\-]+:\d+$")


def check_scheduler(scheduler: str) -> str:
    """The scheduler text if it reads as ``local:N`` (N >= 1) or an address; else a one-line ValueError."""
    m = _LOCAL.match(scheduler)
    if m and int(m.group(1)) >= 1:
        return scheduler
    if not m and _ADDRESS.match(scheduler):
        return scheduler
    raise ValueError(f"--scheduler {scheduler!r}: expected a Dask scheduler address (tcp://host:8786, host:8786) "
                     "or local:N with N >= 1 workers")


def connect(scheduler: str, timeout_s: float = 30.0):
    """(client, cluster or None, kernel threads per worker or None) for ``local:N`` or a scheduler address;
    a ValueError names an unreachable one.

    ``local:N`` starts N worker processes of one Dask thread each, whose numba kernels share this
    machine's cores out among them. On a remote cluster the workers keep their own numba setting
    (``NUMBA_NUM_THREADS`` in their environment; see docs/scaleout.md).
    """
    from distributed import Client, LocalCluster
    check_scheduler(scheduler)
    m = _LOCAL.match(scheduler)
    if m:
        n = int(m.group(1))
        # the worker processes ignore Ctrl-C (they inherit SIG_IGN): a terminal's Ctrl-C reaches the whole process
        # group, and the command that started them decides what stops and what is kept; they end with the cluster
        # a worker stopped by Ctrl-C (DaskExecutor.close(abort=True)) leaves its locks to the resource tracker, which
        # would warn about each at exit: not news to the user
        _quiet = "ignore::UserWarning:multiprocessing.resource_tracker"
        if _quiet not in os.environ.get("PYTHONWARNINGS", ""):
            os.environ["PYTHONWARNINGS"] = ",".join(w for w in (os.environ.get("PYTHONWARNINGS"), _quiet) if w)
        try:
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        except ValueError:  # not the main thread: leave the signals alone
            previous = None
        try:
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        return Client(cluster), cluster, max(1, (os.cpu_count() or 1) // n)
    try:
        client = Client(scheduler, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"cannot reach the Dask scheduler at {scheduler} within {timeout_s:g} s ({exc})") from None
    return client, None, None


def make_executor(scheduler: str | None = None, workers: int | None = None):
    return DaskExecutor(scheduler) if scheduler else LocalExecutor(workers)
