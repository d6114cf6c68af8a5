"""The optimiser's batches on a Dask cluster: a pygmo batch-fitness evaluator and its worker set-up.

The campaign's runs on a cluster are nasp_drake.campaign.scaleout.

Two levels of parallelism, both through the one executor abstraction (nasp_drake.runtime.executor):

- **Within a generation** (``--algorithm moead_gen``): :class:`DaskBatchEvaluator` is a pygmo
  user-defined bfe. It cuts the population's decision vectors into contiguous chunks, sends each
  chunk to the cluster as one task (the worker calls the problem's own ``batch_fitness``, so the
  penalties and the decoder are those of nasp_drake.campaign.problem), and returns the fitness vector in
  population order. A chunk whose worker is lost is computed again (Dask reschedules it; if the
  scheduler gives up on it, this evaluator resubmits it under a new key), and each chunk's result
  is taken exactly once, so no individual is lost or counted twice. Each worker loads the vehicle
  tables once and compiles (or loads from numba's cache) the kernels once, when it starts
  (:class:`AscentWorkerSetup`, a Dask worker plugin; also re-run on a worker that replaces a lost
  one), not per task.
- **Across the campaign**: the independent (launch time, seed) runs. With ``moead_gen`` each run is
  driven from a process on this machine (several at once, ``--concurrent-runs``) and its
  generations are spread over the whole cluster; with ``moead`` (one ascent at a time, no batches)
  each run is one Dask task that runs ``optimize.run_one`` on a worker (the campaign directory must
  then be on a file system the workers share). Either way each run writes its own directory
  atomically as ``optimize.run_one`` always does; a failing run is reported and the others go on;
  ``--resume`` continues each from its own checkpoint.

The results do not depend on where the ascents run: the same seed and settings give the same front
in one process, on one worker or on many (tests/test_scaleout.py).

pygmo hands a bfe a *copy* of the problem, so outcomes recorded on it (termination reason, payload,
read by ``optimize._population_table``) would be lost. :func:`population_bfe` and :func:`attach`
give the population's problem a :class:`SharedOutcomes` record that all pygmo's copies of it share.
"""

from __future__ import annotations

import copy
import hashlib
import pickle
import threading
import uuid
import weakref
from collections import OrderedDict
from pathlib import Path

import numpy as np

# --------------------------------------------------------------------------------------------------
# worker side: one vehicle per table directory and one kernel compilation per worker process
# --------------------------------------------------------------------------------------------------

_LOCK = threading.RLock()
_VEHICLES: dict = {}
_PROBLEMS: OrderedDict = OrderedDict()  # problem key -> AscentProblem template (no vehicle, no outcomes)
_MAX_PROBLEMS = 64
#: what this process did (read by the tests through ``client.run(worker_stats)``)
_STATS = {"vehicle_loads": 0, "warm_ups": 0, "chunks": 0, "ascents": 0}
_WORKER = {"numba_threads": None}


def worker_stats() -> dict:
    """Counters of this process: vehicle loads, kernel warm-ups, chunks and ascents evaluated."""
    with _LOCK:
        return dict(_STATS, numba_threads=_WORKER["numba_threads"])


def worker_vehicle(table_dir: str):
    """The vehicle of ``table_dir``, loaded once per process and then shared by every task."""
    with _LOCK:
        vehicle = _VEHICLES.get(table_dir)
        if vehicle is None:
            from ..model.vehicle.data import load_vehicle
            vehicle = _VEHICLES[table_dir] = load_vehicle(Path(table_dir))
            _STATS["vehicle_loads"] += 1
        return vehicle


def _warm_up(table_dir: str):
    """Compile (or load from numba's cache) the batch kernel once, on a two-step ascent."""
    from ..gnc.decision import nominal_decision
    from ..simulation.scenario import AscentScenario
    from ..simulation.evaluate import evaluate_batch
    with _LOCK:
        vehicle = worker_vehicle(table_dir)
        _apply_numba_threads()
        evaluate_batch([nominal_decision()], AscentScenario(duration_s=0.2), vehicle)
        _STATS["warm_ups"] += 1


def _configured_threads():
    return _WORKER["numba_threads"]


def _kernel_threads() -> int:
    """The threads one batch kernel call uses in this process."""
    import numba
    return int(_WORKER["numba_threads"] or numba.config.NUMBA_NUM_THREADS)


def _apply_numba_threads():
    # numba's thread count is a per-thread setting: apply it in the thread that runs the task
    n = _WORKER["numba_threads"]
    if n:
        import numba
        numba.set_num_threads(min(int(n), numba.config.NUMBA_NUM_THREADS))


try:
    from distributed import WorkerPlugin as _WorkerPluginBase
except ImportError:  # dask is an optional dependency; everything else here works without it
    _WorkerPluginBase = object


class AscentWorkerSetup(_WorkerPluginBase):
    """Dask worker plugin: sets the kernels' thread count and, in the background, loads the vehicle
    tables and compiles the kernels once when a worker starts (the first task waits for it)."""

    name = "nasp_drake-ascent-setup"

    def __init__(self, numba_threads: int | None = None, table_dirs=()):
        self.numba_threads = numba_threads
        self.table_dirs = tuple(str(t) for t in table_dirs)

    def setup(self, worker):
        _WORKER["numba_threads"] = self.numba_threads
        if self.table_dirs:
            # off the worker's event loop: a cold numba cache takes minutes to compile
            threading.Thread(target=lambda: [_warm_up(t) for t in self.table_dirs], daemon=True,
                             name="nasp_drake-warm-up").start()


def register_worker_setup(client, numba_threads: int | None = None, table_dirs=()):
    """Register :class:`AscentWorkerSetup` on every worker of ``client``'s cluster, now and later."""
    client.register_plugin(AscentWorkerSetup(numba_threads, table_dirs), name=AscentWorkerSetup.name)


def _problem_template(key: str, blob: bytes):
    with _LOCK:
        template = _PROBLEMS.get(key)
        if template is None:
            template = _PROBLEMS[key] = pickle.loads(blob)
            while len(_PROBLEMS) > _MAX_PROBLEMS:
                _PROBLEMS.popitem(last=False)
        else:
            _PROBLEMS.move_to_end(key)
        return template


def _with_vehicle(template):
    """A private copy of the problem (its own outcome record) that uses this process's vehicle."""
    problem = copy.copy(template)
    problem.last_results = {}
    if hasattr(problem, "_vehicle"):  # AscentProblem caches its vehicle there; else it loads its own once
        problem._vehicle = worker_vehicle(problem.table_dir)
    return problem


def evaluate_chunk(key: str, blob: bytes, dvs: np.ndarray):
    """One chunk on a worker: (fitness rows (m, nobj), outcomes in row order) from the problem's batch_fitness."""
    problem = _with_vehicle(_problem_template(key, blob))
    with _LOCK:
        _apply_numba_threads()
    fitness = np.asarray(problem.batch_fitness(dvs), dtype=float).reshape(len(dvs), -1)
    outcomes = [problem.last_results.get(np.asarray(x, dtype=float).tobytes()) for x in dvs]
    with _LOCK:
        _STATS["chunks"] += 1
        _STATS["ascents"] += len(dvs)
    return fitness, outcomes


# --------------------------------------------------------------------------------------------------
# driver side: the pygmo user-defined bfe
# --------------------------------------------------------------------------------------------------

class SharedOutcomes(dict):
    """The problem's outcome record (``AscentProblem.last_results``), shared by all pygmo's deep copies of
    the problem (so the copy that pygmo hands a bfe records into the population's problem); it
    pickles as a plain dict (checkpoints, workers)."""

    def __deepcopy__(self, memo):
        return self

    def __reduce__(self):
        return (dict, (dict(self),))


def share_outcomes(udp):
    """Give a problem (the UDP) a :class:`SharedOutcomes` record holding what it has recorded so far."""
    if not isinstance(udp.last_results, SharedOutcomes):
        udp.last_results = SharedOutcomes(udp.last_results)
    return udp


def _lost_worker_errors():
    import asyncio
    import concurrent.futures as cf

    from distributed.comm.core import CommClosedError
    from distributed.scheduler import KilledWorker
    errors = [KilledWorker, CommClosedError, asyncio.CancelledError, cf.CancelledError]
    try:
        from distributed.client import FutureCancelledError
        errors.append(FutureCancelledError)
    except ImportError:
        pass
    return tuple(errors)


#: this process's connections by scheduler address (shared by an evaluator's copies)
_CLIENTS = weakref.WeakValueDictionary()

#: resubmissions made by the evaluators of this process (a lost worker's chunks)
RESUBMISSIONS = {"count": 0}


class DaskBatchEvaluator:
    """pygmo user-defined batch-fitness evaluator (``pygmo.bfe(DaskBatchEvaluator(client))``) on a Dask cluster.

    ``client``: a ``distributed.Client`` (or ``address``: a scheduler address, connected on first use).
    ``chunk_size``: ascents per task; default: the kernel threads of a worker (see :meth:`chunks`).
    ``max_resubmits``: how often one chunk is resubmitted after the scheduler gave up on it.
    Pickles without its client (a checkpoint keeps only the address).
    """

    def __init__(self, client=None, address: str | None = None, chunk_size: int | None = None, max_resubmits=3):
        if client is None and address is None:
            raise ValueError("DaskBatchEvaluator needs a distributed.Client or a scheduler address")
        if chunk_size is not None and int(chunk_size) < 1:
            raise ValueError(f"chunk_size must be at least 1, got {chunk_size}")
        self._client = client
        self.address = address if address is not None else client.scheduler.address
        if client is not None:
            _CLIENTS[self.address] = client
        self.chunk_size = None if chunk_size is None else int(chunk_size)
        self.max_resubmits = int(max_resubmits)
        self._width = None

    # pygmo deep-copies a bfe; the copies share the connection
    def __deepcopy__(self, memo):
        clone = copy.copy(self)
        return clone

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_client"] = None
        state["_width"] = None
        return state

    @property
    def client(self):
        if self._client is None or self._client.status != "running":
            # pygmo copies a bfe through pickle: the copies find this process's connection by its address
            client = _CLIENTS.get(self.address)
            if client is None or client.status != "running":
                from distributed import Client
                client = _CLIENTS[self.address] = Client(self.address, timeout="30s")
            self._client = client
        return self._client

    def get_name(self):
        return f"nasp_drake Dask batch evaluator ({self.address})"

    def kernel_threads(self) -> int:
        """The most threads one worker's batch kernel runs (numba threads per Dask worker thread)."""
        if self._width is None:
            self._width = max(1, max(self.client.run(_kernel_threads).values(), default=1))
        return self._width

    def chunks(self, n: int) -> list[tuple[int, int]]:
        """Contiguous [start, stop) slices of a batch of n ascents.

        Default: one ascent per kernel thread of a worker (one per task on single-core workers), the
        finest grain, because the ascents' lengths differ by a factor of five or more and a task
        costs only milliseconds against an ascent's second (docs/scaleout.md)."""
        size = self.chunk_size or self.kernel_threads()
        return [(a, min(a + size, n)) for a in range(0, n, size)]

    def __call__(self, prob, dvs):
        from distributed import as_completed

        from .problem import AscentProblem
        udp = prob.extract(AscentProblem)
        if udp is None:
            raise TypeError(f"DaskBatchEvaluator evaluates nasp_drake.campaign.problem.AscentProblem, got {prob.get_name()}")
        x = np.asarray(dvs, dtype=float).reshape(-1, prob.get_nx())
        if len(x) == 0:
            return np.zeros(0)
        slim = copy.copy(udp)  # without its vehicle (AscentProblem.__getstate__) and without outcomes
        slim.last_results = {}
        blob = pickle.dumps(slim)
        key = hashlib.sha1(blob).hexdigest()
        slices = self.chunks(len(x))
        batch = uuid.uuid4().hex
        client = self.client

        def submit(i, attempt):
            a, b = slices[i]
            return client.submit(evaluate_chunk, key, blob, x[a:b], key=f"nasp-ascents-{batch}-{i}-{attempt}",
                                 pure=False)

        owner, attempts, results = {}, [0] * len(slices), [None] * len(slices)
        futures = []
        for i in range(len(slices)):
            f = submit(i, 0)
            owner[f.key] = i
            futures.append(f)
        lost = _lost_worker_errors()
        from . import problem as problem_module
        pending = as_completed(futures)
        for future in pending:
            if problem_module.INTERRUPTED:
                # Ctrl-C: the generation is discarded (optimizer.run_one), so stop waiting for its ascents (their
                # futures are released with this frame; the cluster drops what no one holds)
                return np.ones(2 * len(x))
            i = owner.pop(future.key)
            try:
                results[i] = future.result()
            except lost as exc:
                attempts[i] += 1
                if attempts[i] > self.max_resubmits:
                    raise RuntimeError(f"ascents {slices[i][0]}..{slices[i][1] - 1} of the batch lost their worker "
                                       f"{attempts[i]} times; giving up ({exc!r})") from exc
                RESUBMISSIONS["count"] += 1
                again = submit(i, attempts[i])
                owner[again.key] = i
                futures.append(again)
                pending.add(again)
            finally:
                future.release()
        fitness = np.concatenate([r[0] for r in results])
        for xi, outcome in zip(x, (o for r in results for o in r[1])):
            udp.last_results[xi.tobytes()] = outcome  # shared with the population's problem (share_outcomes)
        return fitness.ravel()


# --------------------------------------------------------------------------------------------------
# hooks called from optimize.run_one
# --------------------------------------------------------------------------------------------------

def population_bfe(prob, evaluator=None):
    """The bfe for the first population of ``prob`` (a pygmo.problem): in-process, or ``evaluator``'s."""
    import pygmo as pg

    from .problem import AscentProblem
    if evaluator is None:
        return pg.bfe(pg.member_bfe())
    share_outcomes(prob.extract(AscentProblem))
    return pg.bfe(evaluator)


def attach(algo, pop, evaluator=None):
    """Give the algorithm (if it takes a bfe: moead_gen, nsga2, ...) ``evaluator``, or the in-process
    member_bfe when None: a checkpoint may hold the bfe of an earlier session's cluster."""
    import pygmo as pg

    from .problem import AscentProblem
    bfe = pg.bfe(pg.member_bfe()) if evaluator is None else pg.bfe(evaluator)
    if evaluator is not None:
        share_outcomes(pop.problem.extract(AscentProblem))
    for uda_type in (pg.moead_gen, pg.nsga2, pg.gaco, pg.pso_gen, pg.cmaes, pg.xnes, pg.sea, pg.sga):
        uda = algo.extract(uda_type)
        if uda is not None and hasattr(uda, "set_bfe"):
            uda.set_bfe(bfe)
            break
    return algo
