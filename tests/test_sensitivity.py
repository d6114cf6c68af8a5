"""Sensitivity toolkit: perturbations wrap the scenario, sweeps survive failures, Dask works."""

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

from nasp_drake.gnc.decision import nominal_decision
from nasp_drake.simulation.scenario import AscentScenario
from nasp_drake.simulation.evaluate import evaluate
from nasp_drake.model.vehicle.tables import DEFAULT_TABLE_DIR as _TABLES_DEFAULT
from sensitivity import catalogue
from nasp_drake.runtime.executor import LocalExecutor
from sensitivity.sweep import main, run_case, run_cases, sobol_indices, wilson_interval
from synthetic import synthetic_vehicle, write_synthetic_table_dir

SHORT = 12.0


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    return write_synthetic_table_dir(tmp_path_factory.mktemp("tables"))


def test_zero_perturbation_reproduces_the_unperturbed_run_for_every_catalogue_entry():
    vehicle = synthetic_vehicle()
    scenario = AscentScenario(duration_s=SHORT)
    base = evaluate(nominal_decision(), scenario, vehicle)
    for name, p in catalogue.CATALOGUE.items():
        s, d = p.apply(scenario, nominal_decision(), 0.0)
        r = evaluate(d, s, vehicle)
        assert np.array_equal(r.final_state, base.final_state), name
    s, d = catalogue.get("elevon_bias").apply(scenario, nominal_decision(), 0.5)
    assert s.actuator_bias[0] == s.actuator_bias[1] == pytest.approx(np.radians(0.5)) and s.actuator_bias[2] == 0.0


def test_unknown_parameter_lists_the_valid_ones(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--param", "warp_drive", "--out", "/tmp/never"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "unknown perturbation 'warp_drive'" in err and "elevon_bias" in err and "tvc_bias" in err


def test_one_at_a_time_sweep_writes_table_and_plots(tmp_path, tables):
    assert main(["--param", "pull_up_altitude", "--levels", "0.5", "--tables", str(tables), "--out", str(tmp_path),
                 "--workers", "1", "--quiet"]) == 0
    table = pd.read_csv(tmp_path / "sweep.csv")
    assert list(table["level"]) == [0.0, 0.5] and set(table["parameter"]) == {"pull_up_altitude"}
    for col in ("termination_reason", "reached_target", "failed", "failure_reason", "case_hash", "final_altitude_m",
                "payload_kg", "f1", "f2", "max_dynamic_pressure_pa", "max_heat_flux_wm2", "max_axial_acceleration_g0"):
        assert col in table.columns
    assert (tmp_path / "altitude_time.png").exists() and (tmp_path / "outputs_vs_level.png").exists()


def test_a_failing_run_does_not_lose_the_sweep_and_a_rerun_skips_finished_runs(tmp_path, tables):
    decision = dataclasses.asdict(nominal_decision())
    base = {"decision": decision, "launch_time_s": 0.0, "tables": str(tables)}
    cases = [{**base, "index": 0, "levels": {"bank": 0.0}},
             {**base, "index": 1, "levels": {"pull_up_altitude": 100.0}},  # beyond the cut-off: invalid decision
             {**base, "index": 2, "levels": {"bank": 0.5}}]
    rows, errors = run_cases(cases, tmp_path, LocalExecutor(1), quiet=True)
    assert [r["index"] for r in rows] == [0, 2] and list(errors) == [1] and "pull_up_altitude_km" in errors[1]
    lines = (tmp_path / "results.jsonl").read_text().splitlines()
    rows2, _ = run_cases(cases[:1] + cases[2:], tmp_path, LocalExecutor(1), quiet=True)
    assert len((tmp_path / "results.jsonl").read_text().splitlines()) == len(lines)  # nothing re-run
    assert rows2[0]["f1"] == rows[0]["f1"]


def test_monte_carlo_with_sobol_indices(tmp_path, tables):
    assert main(["--monte-carlo", "4", "--dist", "bank=normal:0,0.5", "--dist", "initial_speed=uniform:-2,2",
                 "--seed", "3", "--sobol", "--tables", str(tables), "--out", str(tmp_path), "--workers", "1",
                 "--quiet", "--duration", "60"]) == 0
    summary = json.loads((tmp_path / "run.json").read_text())["summary"]
    assert summary["runs"] == 4 * (2 + 2) and summary["finished"] == summary["runs"]
    assert set(summary["sobol_payload"]) == {"bank", "initial_speed"}
    table = pd.read_csv(tmp_path / "sweep.csv")
    assert summary["success_rate"] == pytest.approx((~table["failed"]).mean())
    assert json.loads((tmp_path / "run.json").read_text())["duration_s"] == 60.0


def test_dask_local_cluster_runs_the_same_case(tables):
    distributed = pytest.importorskip("distributed")
    from nasp_drake.runtime.executor import DaskExecutor
    case = {"decision": dataclasses.asdict(nominal_decision()), "launch_time_s": 0.0, "tables": str(tables),
            "index": 0, "levels": {"bank": 0.25}}
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        (i, remote), = list(DaskExecutor(client).map_unordered(run_case, [case]))
    local = run_case(case)
    assert i == 0 and remote["f1"] == local["f1"] and remote["termination_reason"] == local["termination_reason"]


def test_duration_out_of_range_is_one_line(tmp_path, tables, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--param", "bank", "--tables", str(tables), "--out", str(tmp_path), "--duration", "0", "--quiet"])
    assert exc.value.code == 2 and "--duration must be in (0, 4000]" in capsys.readouterr().err


def test_statistics_helpers():
    lo, hi = wilson_interval(8, 10)
    assert lo < 0.8 < hi and 0.0 < lo and hi < 1.0
    rng = np.random.default_rng(0)
    n = 4000
    a, b = rng.random((n, 2)), rng.random((n, 2))
    f = lambda x: 4.0 * x[:, 0] + 1.0 * x[:, 1]  # variance shares 16/17 and 1/17
    fa, fb = f(a), f(b)
    fab = [f(np.where(np.arange(2) == j, b, a)) for j in range(2)]
    first, total = sobol_indices(fa, fb, fab)
    assert first[0] == pytest.approx(16 / 17, abs=0.05) and total[1] == pytest.approx(1 / 17, abs=0.02)


# ---------------------------------------------------------------- caches keyed by the full case (issue 16)


def _sweep(out, tables, *extra):
    return main(["--tables", str(tables), "--out", str(out), "--workers", "1", "--quiet", *extra])


def test_a_rerun_with_another_decision_vector_recomputes_instead_of_reusing(tmp_path, tables):
    first = nominal_decision().to_dict()
    other = {**first, "gamma_1_deg": first["gamma_1_deg"] + 2.0}
    (tmp_path / "a.json").write_text(json.dumps(first))
    (tmp_path / "b.json").write_text(json.dumps(other))
    out = tmp_path / "out"
    assert _sweep(out, tables, "--param", "bank", "--levels", "0.5", "--decision-vector", str(tmp_path / "a.json")) == 0
    a = pd.read_csv(out / "sweep.csv")
    assert _sweep(out, tables, "--param", "bank", "--levels", "0.5", "--decision-vector", str(tmp_path / "b.json")) == 0
    b = pd.read_csv(out / "sweep.csv")
    assert len(b) == 2 and set(a["case_hash"]).isdisjoint(b["case_hash"])
    direct = run_case({"decision": other, "launch_time_s": 0.0, "tables": str(tables), "index": 0,
                       "levels": {"bank": 0.5}, "failure_rule": "strict"})
    for col in ("final_altitude_m", "max_dynamic_pressure_pa"):  # (on synthetic tables every run fails: f1 = f2 = 1)
        assert b.loc[b["level"] == 0.5, col].item() == direct[col] != a.loc[a["level"] == 0.5, col].item()
    # the same command again reuses exactly its own results: nothing is flown
    lines = len((out / "results.jsonl").read_text().splitlines())
    assert _sweep(out, tables, "--param", "bank", "--levels", "0.5", "--decision-vector", str(tmp_path / "b.json")) == 0
    assert len((out / "results.jsonl").read_text().splitlines()) == lines
    # another parameter: its own rows, never the old ones relabelled
    assert _sweep(out, tables, "--param", "heading", "--levels", "0.5", "--decision-vector",
                  str(tmp_path / "b.json")) == 0
    c = pd.read_csv(out / "sweep.csv")
    assert set(c["parameter"]) == {"heading"} and list(c["level"]) == [0.0, 0.5]
    assert c.loc[1, "case_hash"] not in set(b["case_hash"])


def test_the_case_hash_covers_every_input():
    from sensitivity.sweep import case_key
    base = {"decision": dataclasses.asdict(nominal_decision()), "launch_time_s": 0.0, "tables": str(_TABLES_DEFAULT),
            "index": 0, "levels": {"bank": 0.5}, "failure_rule": "strict"}
    keys = {case_key(base), case_key({**base, "index": 7})}
    assert len(keys) == 1  # the position in a sweep is not part of the case
    variants = [{**base, "launch_time_s": 600.0}, {**base, "levels": {"bank": 0.25}}, {**base, "levels": {"heading": 0.5}},
                {**base, "failure_rule": "thesis"},
                {**base, "decision": {**base["decision"], "gamma_2_deg": base["decision"]["gamma_2_deg"] + 1e-12}}]
    assert len({case_key(v) for v in variants} | keys) == len(variants) + 1


# ---------------------------------------------------------------- bad input (issue 15): one line, exit 2


def _refused(capsys, argv, *needles):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, (needle, err)


@pytest.mark.parametrize("flags,needles", [
    (["--launch-time", "nan"], ("--launch-time must be finite and within +-86400 s",)),
    (["--launch-time", "inf"], ("--launch-time must be finite",)),
    (["--launch-time", "1e12"], ("--launch-time must be finite",)),
    (["--workers", "-2"], ("--workers must be at least 1, got -2",)),
    (["--workers", "0"], ("--workers must be at least 1",)),
    (["--levels", "nan"], ("--levels must be finite",)),
    (["--from-run", "/nonexistent/run"], ("--from-run /nonexistent/run: not a finished optimisation run",)),
])
def test_bad_sweep_flags_get_one_line(tmp_path, tables, capsys, flags, needles):
    _refused(capsys, ["--param", "bank", "--tables", str(tables), "--out", str(tmp_path / "o"), *flags], *needles)


def test_negative_seed_is_refused(tmp_path, tables, capsys):
    _refused(capsys, ["--monte-carlo", "4", "--dist", "bank=normal:0,0.5", "--seed", "-1", "--tables", str(tables),
                      "--out", str(tmp_path / "o")], "--seed must lie in [0, 2^63)")


@pytest.mark.parametrize("content,needles", [
    ("3", ("holds a JSON object of parameters by name", "got int")),
    ('"gamma"', ("got str",)),
    ("null", ("got NoneType",)),
    ("gamma400", ("gamma_1_deg = 400.0 is outside its meaningful range [-90, 90]",)),
    ("steepness0", ("steepness = 0.0 is outside its meaningful range (0, 100]",)),
    ("lateral_no", ("lateral must be true or false, got 'no'",)),
    ("none_value", ("gamma_2_deg must be a finite number, got None",)),
])
def test_bad_decision_vector_files_get_one_line(tmp_path, tables, capsys, content, needles):
    d = nominal_decision().to_dict()
    special = {"gamma400": {**d, "gamma_1_deg": 400.0}, "steepness0": {**d, "lateral": True, "steepness": 0.0},
               "lateral_no": {**d, "lateral": "no"}, "none_value": {**d, "gamma_2_deg": None}}
    path = tmp_path / "dv.json"
    path.write_text(json.dumps(special[content]) if content in special else content)
    _refused(capsys, ["--param", "bank", "--decision-vector", str(path), "--tables", str(tables), "--out",
                      str(tmp_path / "o")], *needles)


def test_out_naming_a_file_or_a_read_only_folder_is_refused(tmp_path, tables, capsys):
    import os
    afile = tmp_path / "f.txt"
    afile.write_text("x")
    _refused(capsys, ["--param", "bank", "--tables", str(tables), "--out", str(afile)], "is a file, not a folder")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who can write a read-only folder (root)")
        _refused(capsys, ["--param", "bank", "--levels", "0.5", "--tables", str(tables), "--out", str(locked / "o")],
                 "cannot be written")
    finally:
        locked.chmod(0o755)


def test_a_killed_sweep_leaves_no_worker_processes(tmp_path, tables):
    import signal
    import subprocess
    import sys
    import time
    psutil = pytest.importorskip("psutil")
    proc = subprocess.Popen([sys.executable, "-m", "sensitivity.sweep", "--param", "bank", "--levels", "0.1", "0.2",
                             "0.3", "--tables", str(tables), "--out", str(tmp_path / "o"), "--workers", "2", "--quiet"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parent = psutil.Process(proc.pid)
    deadline = time.time() + 120
    children = []
    while time.time() < deadline and len(children) < 2:
        time.sleep(0.5)
        children = parent.children(recursive=True)
    assert len(children) >= 2, "the sweep never started its workers"
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=30)
    gone, alive = psutil.wait_procs(children, timeout=15)
    assert not alive, [p.cmdline() for p in alive]
