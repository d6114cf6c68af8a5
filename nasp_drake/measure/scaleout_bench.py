"""Scale-out measurements (printed numbers, not tests): python -m nasp_drake.measure.scaleout_bench [--ascents 48]

- per-task overhead of the Dask cluster: round trip of one trivial task, and the amortised cost of
  a thousand (client.map);
- one batch of ``--ascents`` random decision vectors (the default bounds, full 4000 s scenario, real
  tables) in this process (numba threads on all cores) against DaskBatchEvaluator on ``local:N``
  worker processes of one kernel thread each, for several chunk sizes; runs interleaved, minimum
  of ``--repeats``; efficiency = in-process time / cluster time on the same cores;
- the serial work per generation on the driver, for a population of ``--population``: pygmo's
  moead_gen step (with a free bfe), the evaluator's own work (copy, pickle, chunking, recording),
  and optimize.run_one's writing (population table, CSV, checkpoint).

Prints ``uptime`` before and after: this machine's cores are shared, so read the minimum.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import pickle
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


def _uptime():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def _noop(x):
    return x


class _FreeBfe:
    """Objectives without an ascent (for timing pygmo's own work)."""

    def __call__(self, prob, dvs):
        x = np.asarray(dvs).reshape(-1, prob.get_nx())
        return np.column_stack([x[:, 0] / 60.0, 1.0 - x[:, 0] / 60.0 + 0.01 * x[:, 1]]).ravel()


def static_blocks(sim, threads):
    """Simulated seconds per thread under numba prange's static split (equal contiguous blocks)."""
    return [float(b.sum()) for b in np.array_split(np.asarray(sim), threads)]


def cpu_s_per_simulated_s(out: dict) -> float:
    """One core's wall time per simulated second, from the in-process batch: its slowest static block."""
    return min(out["batch_s"]["in_process"]) / max(static_blocks(out["simulated_s"]["values"], out["threads"]))


def project(out: dict, workers: int, population=300, chunk=None, draws=200, seed=0) -> dict:
    """Efficiency of one moead_gen generation on ``workers`` single-core workers, on paper.

    Each ascent costs ``cpu_s_per_simulated_s`` times its simulated time (drawn from the measured
    batch); chunks go, in population order, to whichever worker is free first (Dask's behaviour
    for equal tasks), each paying the measured amortised task overhead; the driver's serial work
    (pygmo step, evaluator, writing) runs while the workers idle. Efficiency = total ascent work /
    (workers x generation time); mean and worst over ``draws`` random populations.
    """
    import heapq
    rng = np.random.default_rng(seed)
    sim = np.asarray(out["simulated_s"]["values"])
    cost = cpu_s_per_simulated_s(out)
    overhead, serial = out["task_amortised_s"], out["serial_per_generation_s"]
    size = chunk or 1
    eff = []
    for _ in range(draws):
        t = rng.choice(sim, population) * cost
        tasks = [t[a:a + size].sum() + overhead for a in range(0, population, size)]
        free = [0.0] * workers
        for task in tasks:
            heapq.heappush(free, heapq.heappop(free) + task)
        eff.append(t.sum() / (workers * (max(free) + serial)))
    return {"workers": workers, "chunk": size, "mean": float(np.mean(eff)), "worst": float(np.min(eff)),
            "serial_fraction": serial / (serial + float(np.mean([rng.choice(sim, population).sum() * cost
                                                                   for _ in range(20)])))}


def project_campaign(out: dict, workers: int, runs: int, population=300, chunk=None, generations=20, seed=0):
    """Efficiency of ``runs`` moead_gen runs driven at once (``--concurrent-runs``) on ``workers`` single-core
    workers: each run submits its next generation when its last one is back plus the serial work;
    the scheduler serves the chunks first come, first served. A discrete-event model on the
    measured ascent times, task overhead and serial work (see :func:`project`)."""
    import heapq
    rng = np.random.default_rng(seed)
    sim = np.asarray(out["simulated_s"]["values"])
    cost = cpu_s_per_simulated_s(out)
    overhead, serial = out["task_amortised_s"], out["serial_per_generation_s"]
    size = chunk or 1
    free = [0.0] * workers
    pending, seq, work = [], 0, 0.0
    remaining, finish, gen = [0] * runs, [0.0] * runs, [0] * runs

    def submit(r, at):
        nonlocal seq, work
        t = rng.choice(sim, population) * cost
        work += t.sum()
        for a in range(0, population, size):
            heapq.heappush(pending, (at, seq, r, t[a:a + size].sum() + overhead))
            seq += 1
            remaining[r] += 1

    for r in range(runs):
        submit(r, 0.0)
    end_all = 0.0
    while pending:
        ready, _, r, d = heapq.heappop(pending)
        end = max(heapq.heappop(free), ready) + d
        heapq.heappush(free, end)
        remaining[r] -= 1
        finish[r] = max(finish[r], end)
        end_all = max(end_all, end)
        if remaining[r] == 0:
            gen[r] += 1
            if gen[r] < generations:
                submit(r, finish[r] + serial)
    return {"workers": workers, "runs": runs, "chunk": size, "efficiency": work / (workers * end_all)}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.measure.scaleout_bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--ascents", type=int, default=48)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--chunks", type=int, nargs="+", default=[4, 8, 24])
    parser.add_argument("--population", type=int, default=300)
    parser.add_argument("--json", help="write the numbers here too")
    parser.add_argument("--project-from", help="only the projection, from the JSON of an earlier measurement")
    args = parser.parse_args(argv)
    if args.project_from:
        out = json.loads(Path(args.project_from).read_text())
        for w in (2, 32, 64):
            for c in (1, 2, 4):
                p = project(out, w, args.population, c)
                print(f"{w:3d} workers, chunk {p['chunk']}: efficiency mean {p['mean']:.1%}, worst {p['worst']:.1%} "
                      f"(serial fraction {p['serial_fraction']:.3%})")
        for w in (32, 64):
            for k in (1, 2, 4, 8):
                for c in (1, 2):
                    p = project_campaign(out, w, k, args.population, c)
                    print(f"{w:3d} workers, {k} runs at once, chunk {p['chunk']}: efficiency {p['efficiency']:.1%}")
        return 0

    import distributed  # noqa: F401  (fail early without dask[distributed])
    import pygmo as pg

    from ..campaign import scaleout
    from ..runtime.executor import connect
    from ..campaign.problem import AscentProblem

    out = {"uptime_before": _uptime(), "cores": os.cpu_count()}
    print(out["uptime_before"], flush=True)
    problem = AscentProblem()
    rng = np.random.default_rng(2022)
    x = problem.lower + (problem.upper - problem.lower) * rng.random((args.ascents, len(problem.names)))
    problem.batch_fitness(x[:2])  # compile / load the kernels here

    client, cluster, threads = connect(f"local:{args.workers}")
    scaleout.register_worker_setup(client, threads, (problem.table_dir,))
    while not all(s["warm_ups"] for s in client.run(scaleout.worker_stats).values()):
        time.sleep(0.5)
    # per-task overhead
    rt = []
    for _ in range(200):
        t = time.perf_counter()
        client.submit(_noop, 1, pure=False).result()
        rt.append(time.perf_counter() - t)
    t = time.perf_counter()
    client.gather(client.map(_noop, range(1000), pure=False))
    amortised = (time.perf_counter() - t) / 1000
    out["task_round_trip_s"] = {"min": min(rt), "median": float(np.median(rt))}
    out["task_amortised_s"] = amortised
    print(f"trivial task round trip: min {min(rt) * 1e3:.2f} ms, median {np.median(rt) * 1e3:.2f} ms; "
          f"1000 mapped: {amortised * 1e3:.3f} ms per task", flush=True)

    prob = pg.problem(problem)
    times = {"in_process": []}
    evaluators = {c: scaleout.DaskBatchEvaluator(client, chunk_size=c) for c in args.chunks}
    for c in args.chunks:
        times[f"chunk_{c}"] = []
    reference = None
    for r in range(args.repeats):
        problem.last_results.clear()
        t = time.perf_counter()
        f_here = problem.batch_fitness(x)
        times["in_process"].append(time.perf_counter() - t)
        reference = f_here if reference is None else reference
        for c, ev in evaluators.items():
            t = time.perf_counter()
            f = ev(prob, x.ravel())
            times[f"chunk_{c}"].append(time.perf_counter() - t)
            assert np.array_equal(f, f_here), "the cluster's fitness differs from the in-process one"
        print(f"repeat {r}: " + ", ".join(f"{k} {v[-1]:.2f} s" for k, v in times.items()), flush=True)
    best = {k: min(v) for k, v in times.items()}
    out["batch_s"] = times
    out["efficiency"] = {k: best["in_process"] / v for k, v in best.items() if k != "in_process"}
    sim_s = [r.time_s for r in problem.last_results.values() if r is not None]
    out["simulated_s"] = {"sum": float(np.sum(sim_s)), "min": float(np.min(sim_s)), "max": float(np.max(sim_s)),
                          "values": [float(v) for v in sim_s]}
    import numba
    out["threads"] = numba.get_num_threads()
    out["cpu_s_per_simulated_s"] = cpu_s_per_simulated_s(out)
    ideal = float(np.sum(sim_s)) * out["cpu_s_per_simulated_s"] / out["threads"]
    out["efficiency_vs_balanced"] = {k: ideal / v for k, v in best.items()}
    print("efficiency (in-process / cluster): " + ", ".join(f"{k} {v:.1%}" for k, v in out["efficiency"].items()))
    print("against a perfectly balanced in-process batch: "
          + ", ".join(f"{k} {v:.1%}" for k, v in out["efficiency_vs_balanced"].items()))
    client.close()
    cluster.close()

    # serial work per generation at the campaign's population size
    from ..campaign.optimizer import _population_table
    big = AscentProblem()
    prob = pg.problem(big)
    pop = pg.population(prob, size=args.population, b=pg.bfe(_FreeBfe()), seed=1)
    uda = pg.moead_gen(gen=1, neighbours=20, seed=1)
    uda.set_bfe(pg.bfe(_FreeBfe()))
    algo = pg.algorithm(uda)
    t = time.perf_counter()
    for _ in range(5):
        pop = algo.evolve(pop)
    out["pygmo_step_s"] = (time.perf_counter() - t) / 5
    udp = pop.problem.extract(AscentProblem)
    fake = next(iter(v for v in problem.last_results.values() if v is not None))
    for xi in pop.get_x():
        udp.last_results[np.asarray(xi, dtype=float).tobytes()] = fake
    t = time.perf_counter()
    for _ in range(5):
        ev = scaleout.DaskBatchEvaluator(address="tcp://127.0.0.1:1", chunk_size=2)
        ev.chunks(args.population)
        s = copy.copy(udp)
        s.last_results = {}
        pickle.dumps(s)
        for xi in pop.get_x():
            udp.last_results[np.asarray(xi, dtype=float).tobytes()] = fake
    out["evaluator_driver_s"] = (time.perf_counter() - t) / 5
    import tempfile

    from ..runtime.records import atomic_write, atomic_write_bytes
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        for g in range(5):
            table = _population_table(udp, pop)
            atomic_write(Path(d) / f"gen_{g:04d}.csv", table.to_csv(index=False))
            atomic_write_bytes(Path(d) / "checkpoint.pkl", pickle.dumps({"algorithm": algo, "population": pop}))
        out["writing_s"] = (time.perf_counter() - t) / 5
    out["serial_per_generation_s"] = out["pygmo_step_s"] + out["evaluator_driver_s"] + out["writing_s"]
    print(f"serial per generation (population {args.population}): pygmo {out['pygmo_step_s'] * 1e3:.1f} ms, "
          f"evaluator on the driver {out['evaluator_driver_s'] * 1e3:.1f} ms, writing {out['writing_s'] * 1e3:.1f} ms")
    out["uptime_after"] = _uptime()
    print(out["uptime_after"])
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
