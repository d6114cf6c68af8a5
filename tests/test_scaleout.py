"""Scale-out on Dask LocalClusters: the same front in-process and on 1 or 2 workers, a lost worker loses
nothing, a campaign's runs fail alone and resume (synthetic tables, short ascents)."""

import copy
import json
import pickle
import threading
import time

import numpy as np
import pandas as pd
import pytest

distributed = pytest.importorskip("distributed")
pg = pytest.importorskip("pygmo")

from nasp_drake import optimize  # noqa: E402
from nasp_drake.campaign import dask_bfe, optimizer, scaleout  # noqa: E402
from nasp_drake.campaign.problem import AscentProblem  # noqa: E402
from nasp_drake.simulation.scenario import AscentScenario  # noqa: E402
from synthetic import write_synthetic_table_dir  # noqa: E402

SHORT = AscentScenario(duration_s=100.0)  # [s] 1000 RK4 steps: the take-off run, a fraction of a second


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    return write_synthetic_table_dir(tmp_path_factory.mktemp("tables"))


def cluster(n, processes=False):
    return distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=processes, dashboard_address=None,
                                    silence_logs=50)


def evolve(tables, evaluator, generations=2, size=8, seed=3):
    """moead_gen on the short scenario; (final objectives, recorded termination reasons)."""
    prob = pg.problem(AscentProblem(SHORT, table_dir=tables))
    pop = pg.population(prob, size=size, b=dask_bfe.population_bfe(prob, evaluator), seed=seed)
    algo = pg.algorithm(pg.moead_gen(gen=1, neighbours=4, seed=seed))
    dask_bfe.attach(algo, pop, evaluator)
    for _ in range(generations):
        pop = algo.evolve(pop)
    udp = pop.problem.extract(AscentProblem)
    reasons = [udp.last_results[np.asarray(x, dtype=float).tobytes()].termination_reason for x in pop.get_x()]
    return pop.get_f(), reasons


def test_same_front_in_process_and_on_one_and_two_workers(tables):
    f_here, reasons_here = evolve(tables, None)
    with cluster(1) as cl, distributed.Client(cl) as client:
        dask_bfe.register_worker_setup(client, 1, (str(tables),))
        f_one, reasons_one = evolve(tables, dask_bfe.DaskBatchEvaluator(client))
    with cluster(2) as cl, distributed.Client(cl) as client:
        dask_bfe.register_worker_setup(client, 1, (str(tables),))
        evaluator = dask_bfe.DaskBatchEvaluator(client, chunk_size=3)
        assert evaluator.chunks(8) == [(0, 3), (3, 6), (6, 8)]
        before = client.run(dask_bfe.worker_stats)
        f_two, reasons_two = evolve(tables, evaluator)
        after = client.run(dask_bfe.worker_stats)
    np.testing.assert_array_equal(f_here, f_one)
    np.testing.assert_array_equal(f_here, f_two)
    assert reasons_here == reasons_one == reasons_two  # outcomes recorded on the population's problem
    # the in-process workers share this process: tables loaded once, three generations of 3 chunks
    stats = next(iter(after.values()))
    assert stats["vehicle_loads"] == 1
    assert stats["chunks"] - next(iter(before.values()))["chunks"] == 3 * 3


@pytest.mark.slow  # 30-50 s of worker start-ups; CI runs it with the slow suite
def test_a_worker_killed_mid_generation_loses_nothing(tables):
    import os
    import signal

    import dask
    rng = np.random.default_rng(7)
    problem = AscentProblem(dataclasses_replace(SHORT, duration_s=400.0), table_dir=tables)
    x = problem.lower + (problem.upper - problem.lower) * rng.random((16, len(problem.names)))
    expected = problem.batch_fitness(x)
    dask_bfe.RESUBMISSIONS["count"] = 0
    # the scheduler gives a chunk up at its first lost worker, so this evaluator's resubmission is what saves it
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), cluster(2, processes=True) as cl, \
            distributed.Client(cl) as client:
        dask_bfe.register_worker_setup(client, 1, (str(tables),))
        deadline = time.time() + 600
        while not all(s["warm_ups"] for s in client.run(dask_bfe.worker_stats).values()):
            assert time.time() < deadline, "workers did not warm up"
            time.sleep(0.5)
        prob = pg.problem(problem)
        evaluator = dask_bfe.DaskBatchEvaluator(client, chunk_size=2)
        box = {}
        thread = threading.Thread(target=lambda: box.update(f=evaluator(prob, x.ravel())))
        thread.start()
        victim = None
        while victim is None and thread.is_alive():
            busy = [w for w, tasks in client.processing().items() if tasks]
            victim = busy[0] if len(busy) == 2 else None
            time.sleep(0.01)
        assert victim is not None, "the batch finished before a worker could be killed"
        os.kill(client.run(os.getpid, workers=[victim])[victim], signal.SIGKILL)
        thread.join(600)
        assert victim not in client.scheduler_info()["workers"]
    np.testing.assert_array_equal(box["f"], expected)
    assert dask_bfe.RESUBMISSIONS["count"] >= 1


def dataclasses_replace(obj, **changes):
    import dataclasses
    return dataclasses.replace(obj, **changes)


@pytest.mark.slow  # 30-50 s of worker start-ups; CI runs it with the slow suite
def test_campaign_runs_fail_alone_and_resume(tmp_path, tables, monkeypatch):
    args = ["--population", "5", "--generations", "1", "--algorithm", "moead_gen", "--tables", str(tables), "--quiet"]
    assert optimize.main(["--out", str(tmp_path / "here"), "--seeds", "100", *args]) == 0
    real_run_one = optimizer.run_one

    def flaky(config, t0, seed, run_dir, resume=False, evaluator=None):
        if seed == 200:
            raise RuntimeError("a run that fails")
        return real_run_one(config, t0, seed, run_dir, resume=resume, evaluator=evaluator)

    parser, parsed = optimize._parse(["--out", str(tmp_path / "dask"), "--seeds", "100", "200", *args])
    config, _ = optimizer.config_from_args(parser, parsed)
    with cluster(2) as cl, distributed.Client(cl) as client:
        monkeypatch.setattr(optimizer, "run_one", flaky)
        assert scaleout.run_campaign(config, False, client) == 1
        done = tmp_path / "dask" / "t0_0s" / "seed_100"
        assert (done / "front.csv").exists() and not (tmp_path / "dask" / "t0_0s" / "seed_200" / "front.csv").exists()
        monkeypatch.setattr(optimizer, "run_one", real_run_one)
        stamp = (done / "front.csv").stat().st_mtime_ns
        assert scaleout.run_campaign(config, True, client) == 0
        assert (done / "front.csv").stat().st_mtime_ns == stamp  # a finished run is not run again
        assert json.loads((tmp_path / "dask" / "t0_0s" / "seed_200" / "run.json").read_text())["finished_unix"]
    for name in ("front.csv", "generations/gen_0001.csv"):
        pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "here" / "t0_0s" / "seed_100" / name),
                                      pd.read_csv(done / name))


@pytest.mark.slow
def test_moead_runs_as_dask_tasks_equal_the_in_process_run(tmp_path, tables):
    args = ["--population", "5", "--generations", "1", "--tables", str(tables), "--quiet"]
    assert optimize.main(["--out", str(tmp_path / "here"), *args]) == 0
    assert optimize.main(["--out", str(tmp_path / "dask"), "--scheduler", "local:1", *args]) == 0
    for name in ("front.csv", "generations/gen_0001.csv"):
        pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "here" / "t0_0s" / "seed_100" / name),
                                      pd.read_csv(tmp_path / "dask" / "t0_0s" / "seed_100" / name))


def test_evaluator_and_outcomes_pickle_plainly():
    shared = dask_bfe.SharedOutcomes({b"k": 1})
    assert copy.deepcopy(shared) is shared and type(pickle.loads(pickle.dumps(shared))) is dict
    evaluator = dask_bfe.DaskBatchEvaluator(address="tcp://127.0.0.1:1", chunk_size=4)
    clone = pickle.loads(pickle.dumps(evaluator))
    assert clone._client is None and clone.address == "tcp://127.0.0.1:1"
    assert clone.chunks(10) == [(0, 4), (4, 8), (8, 10)]
    with pytest.raises(ValueError, match="chunk_size must be at least 1"):
        dask_bfe.DaskBatchEvaluator(address="tcp://127.0.0.1:1", chunk_size=0)


def test_bad_scale_out_flags_get_a_one_line_error(tmp_path, tables, capsys):
    base = ["--out", str(tmp_path / "x"), "--population", "5", "--generations", "1", "--tables", str(tables)]
    for extra, message in ((["--scheduler", "local:0"], "local:N with N >= 1"),
                           (["--scheduler", "not an address"], "expected a Dask scheduler address"),
                           (["--scheduler", "local:1", "--algorithm", "moead_gen", "--chunk-size", "0"],
                            "--chunk-size must be at least 1"),
                           (["--scheduler", "local:1", "--algorithm", "moead", "--chunk-size", "4"], "moead_gen only")):
        with pytest.raises(SystemExit) as exc:
            optimize.main(base + extra)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_moead_gen_runs_driven_from_local_processes_equal_the_in_process_runs(tmp_path, tables):
    args = ["--population", "5", "--generations", "1", "--algorithm", "moead_gen", "--seeds", "100", "200",
            "--tables", str(tables), "--quiet"]
    assert optimize.main(["--out", str(tmp_path / "here"), *args]) == 0
    assert optimize.main(["--out", str(tmp_path / "dask"), "--scheduler", "local:2", "--concurrent-runs", "2",
                          *args]) == 0
    for seed in (100, 200):
        for name in ("front.csv", "generations/gen_0001.csv"):
            pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "here" / "t0_0s" / f"seed_{seed}" / name),
                                          pd.read_csv(tmp_path / "dask" / "t0_0s" / f"seed_{seed}" / name))


@pytest.mark.slow  # a local cluster's start-up and a first compile on its workers
@pytest.mark.parametrize("algorithm", ["moead_gen", "moead"])
def test_ctrl_c_on_a_local_cluster_stops_in_one_line_and_resume_finishes(tmp_path, tables, algorithm):
    """A terminal's Ctrl-C (SIGINT to the whole process group: the command and its Dask workers) ends
    ``optimize --scheduler local:2`` with exit 130, no traceback and the resume command; --resume finishes."""
    import os
    import signal
    import subprocess
    import sys

    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "nasp_drake.optimize", "--out", str(out), "--population", "8", "--generations",
           "400", "--duration", "100", "--seeds", "100", "200", "--algorithm", algorithm, "--tables", str(tables),
           "--scheduler", "local:2", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 300
    while not list(out.glob("t0_0s/seed_*/generations/gen_0002.csv")) and time.time() < deadline:
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "continue with: python -m nasp_drake.optimize --resume" in err, err
    # the runs went on to different generations before the interrupt reached them: extend both past the furthest
    done = max(int(p.stem.split("_")[1]) for p in out.glob("t0_0s/seed_*/generations/gen_*.csv"))
    resumed = subprocess.run([sys.executable, "-m", "nasp_drake.optimize", "--resume", str(out), "--generations",
                              str(done + 1), "--scheduler", "local:2", "--quiet"], capture_output=True, text=True,
                             timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    for seed in (100, 200):
        assert (out / "t0_0s" / f"seed_{seed}" / "generations" / f"gen_{done + 1:04d}.csv").is_file()
