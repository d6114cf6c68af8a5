"""The campaign's (launch time, seed) runs on a Dask cluster (``optimize --scheduler``; docs/scaleout.md).

The batches of one generation go to the cluster through nasp_drake.campaign.dask_bfe; here each run is
driven from this machine (moead_gen) or sent whole to a worker (moead), and a failing run is reported
while the others go on.
"""

from __future__ import annotations

import json
import logging
import signal
import sys
import uuid
from pathlib import Path

from .dask_bfe import _LOCK, DaskBatchEvaluator, _apply_numba_threads, _configured_threads, register_worker_setup

# --------------------------------------------------------------------------------------------------
# the campaign
# --------------------------------------------------------------------------------------------------

def _run_dir(root: Path, t0: float, seed: int) -> Path:
    return root / f"t0_{t0:g}s" / f"seed_{seed}"


def _summary(run_dir: Path, table) -> dict:
    return {"run_dir": str(run_dir), "best_f1": float(table["f1"].min()), "best_f2": float(table["f2"].min()),
            "reached": int((table["termination_reason"] == "target_altitude_reached").sum()), "size": len(table)}


def _drive_run(job: dict) -> dict:
    """One moead_gen run driven from this process, its batches on the cluster at ``job['address']``."""
    from distributed import Client

    from .optimizer import install_interrupt_handler, run_one
    install_interrupt_handler(quietly=True)  # this runs in a process of its own: a Ctrl-C reaches it too
    config = job["config"]
    client = Client(job["address"], timeout="30s")
    try:
        evaluator = DaskBatchEvaluator(client, chunk_size=job["chunk_size"])
        run_dir = Path(job["run_dir"])
        return _summary(run_dir, run_one(config, job["t0"], job["seed"], run_dir, resume=job["resume"],
                                         evaluator=evaluator))
    finally:
        client.close()


def _run_task(job: dict) -> dict:
    """One whole run as a Dask task on a worker (``moead``: one ascent at a time, no batches to spread).

    A run that Dask starts again (its first worker was lost) continues from its checkpoint."""
    from .optimizer import run_one
    with _LOCK:
        _apply_numba_threads()
    marker = Path(job["marker"])
    marker.parent.mkdir(parents=True, exist_ok=True)
    again = marker.exists() and marker.read_text() == job["token"]
    marker.write_text(job["token"])
    run_dir = Path(job["run_dir"])
    table = run_one(job["config"], job["t0"], job["seed"], run_dir, resume=job["resume"] or again)
    return _summary(run_dir, table)


def run_campaign(config, resume: bool, scheduler, chunk_size: int | None = None,
                 concurrent_runs: int | None = None) -> int:
    """Every (launch time, seed) run of ``config`` on the Dask cluster ``scheduler`` (an address, ``local:N``
    or a ``distributed.Client``); returns 0 when all finished, 1 when any failed (each is reported)."""
    from distributed import Client

    from ..runtime.executor import DaskExecutor, LocalExecutor
    root = Path(config.out)
    root.mkdir(parents=True, exist_ok=True)
    executor = DaskExecutor(scheduler)
    client = executor.client
    own = not isinstance(scheduler, Client)
    try:
        threads = executor.numba_threads if own else _numba_threads_of(client)
        register_worker_setup(client, threads, (config.tables,))
        jobs = [{"config": config, "t0": float(t0), "seed": int(seed), "resume": bool(resume),
                 "run_dir": str(_run_dir(root, t0, seed))} for t0 in config.launch_times for seed in config.seeds]
        done = {}
        if resume:  # a run that stopped at its end is reported, not flown again
            for i, job in enumerate(jobs):
                table = _finished_table(Path(job["run_dir"]), config.generations)
                if table is not None:
                    done[i] = _summary(Path(job["run_dir"]), table)
        todo = [i for i in range(len(jobs)) if i not in done]
        jobs_todo = [jobs[i] for i in todo]
        if config.algorithm == "moead":
            token = uuid.uuid4().hex
            for job in jobs_todo:
                job.update(token=token, marker=str(root / ".scaleout" / f"t0_{job['t0']:g}s_seed_{job['seed']}"))
            outcomes = executor.map_unordered(_run_task, jobs_todo)
        else:
            address = client.scheduler.address
            k = max(1, min(len(jobs_todo), concurrent_runs or 4))
            for job in jobs_todo:
                job.update(address=address, chunk_size=chunk_size)
            if k == 1 or address.startswith("inproc://"):  # one run, or a cluster only this process can reach
                outcomes = _drive_here(jobs_todo, client, chunk_size)
            else:
                outcomes = LocalExecutor(k).map_unordered(_drive_run, jobs_todo)
        from .optimizer import Interrupted
        failed = interrupted = 0
        for i, outcome in [*done.items(), *((todo[j], o) for j, o in outcomes)]:
            if isinstance(outcome, Interrupted):
                interrupted += 1
                print(str(outcome), file=sys.stderr)
            elif isinstance(outcome, Exception):
                failed += 1
                print(f"{jobs[i]['run_dir']}: failed: {type(outcome).__name__}: {outcome}", file=sys.stderr)
            elif not config.quiet:
                print(f"{outcome['run_dir']}: best f1 {outcome['best_f1']:.4f}, best f2 {outcome['best_f2']:.4f}, "
                      f"{outcome['reached']}/{outcome['size']} reach 120 km")
        if failed:
            print(f"{failed} of {len(jobs)} runs failed; the others are complete. Continue with "
                  f"python -m nasp_drake.optimize --resume {root} --scheduler ...", file=sys.stderr)
        if interrupted:
            from .optimizer import EXIT_INTERRUPTED
            return EXIT_INTERRUPTED
        return 1 if failed else 0
    except KeyboardInterrupt:
        if own:  # the workers' tasks stop where they are (each run keeps its last generation's checkpoint)
            own = False
            executor.close(abort=True)
        raise
    except BaseException:
        logging.getLogger("distributed").setLevel(logging.CRITICAL)  # the workers' shutdown chatter is not news
        raise
    finally:
        if own:
            executor.close()


def _finished_table(run_dir: Path, generations: int):
    """The last population of a run that finished all ``generations``, else None."""
    import pandas as pd
    try:
        meta = json.loads((run_dir / "run.json").read_text())
    except (OSError, json.JSONDecodeError):
        return None
    last = run_dir / "generations" / f"gen_{generations:04d}.csv"
    if not meta.get("finished_unix") or not last.exists() or not (run_dir / "front.csv").exists():
        return None
    return pd.read_csv(last)


def _numba_threads_of(client):
    """The kernel thread count the workers were given by an earlier setup (the same on all), else None."""
    threads = client.run(_configured_threads)
    values = {v for v in threads.values()}
    return values.pop() if len(values) == 1 else None


def _drive_here(jobs, client, chunk_size):
    """moead_gen runs one after the other from this process (a single run, or an in-process cluster)."""
    from . import problem as problem_module
    from .optimizer import Interrupted, run_one
    evaluator = DaskBatchEvaluator(client, chunk_size=chunk_size)
    for i, job in enumerate(jobs):
        if problem_module.INTERRUPTED:  # Ctrl-C: the runs not started stay as they are
            yield i, Interrupted(f"not started (interrupted); continue with: python -m nasp_drake.optimize "
                                 f"--resume {job['config'].out}")
            continue
        try:
            run_dir = Path(job["run_dir"])
            yield i, _summary(run_dir, run_one(job["config"], job["t0"], job["seed"], run_dir, resume=job["resume"],
                                              evaluator=evaluator))
        except Exception as exc:  # noqa: BLE001 - a failing run is reported, the others go on
            yield i, exc


def main_on_cluster(parser, args, config, resume, before_run=None) -> int:
    """``python -m nasp_drake.optimize --scheduler ...``: check the scale-out flags, then run the campaign."""
    from ..runtime.executor import check_scheduler
    try:
        check_scheduler(args.scheduler)
        for flag, value in (("--chunk-size", args.chunk_size), ("--concurrent-runs", args.concurrent_runs)):
            if value is not None and value < 1:
                raise ValueError(f"{flag} must be at least 1, got {value}")
        if args.chunk_size is not None and config.algorithm != "moead_gen":
            raise ValueError("--chunk-size applies to --algorithm moead_gen only (moead evaluates one ascent at a "
                             "time: its runs go to the cluster whole)")
        import distributed  # noqa: F401
    except ImportError:
        parser.exit(2, "error: --scheduler needs dask[distributed] (pip install 'nasp_drake[dask]')\n")
    except ValueError as exc:
        parser.exit(2, f"error: {exc}\n")
    if before_run is not None:
        before_run()  # the plan line, once the scale-out flags are known to be good
    from . import problem as problem_module
    from .optimizer import EXIT_INTERRUPTED, install_interrupt_handler
    # moead_gen runs are driven from here: the first Ctrl-C lets each stop at its generation's end (its checkpoint
    # stays valid); moead runs are tasks on the workers: the first Ctrl-C stops them at once (each keeps the
    # checkpoint of its last finished generation)
    previous = install_interrupt_handler(at_once=config.algorithm != "moead_gen")
    try:
        return run_campaign(config, resume, args.scheduler, chunk_size=args.chunk_size,
                            concurrent_runs=args.concurrent_runs)
    except ValueError as exc:  # an unreachable scheduler
        parser.exit(2, f"error: {exc}\n")
    except KeyboardInterrupt:
        print(f"\ninterrupted: every run keeps the checkpoint of its last finished generation; continue with: "
              f"python -m nasp_drake.optimize --resume {config.out} --scheduler {args.scheduler}", file=sys.stderr,
              flush=True)
        return EXIT_INTERRUPTED
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
        problem_module.INTERRUPTED = False
