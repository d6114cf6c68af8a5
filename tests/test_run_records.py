"""A run's settings travel with it: run.json records the whole scenario, and the commands that read a run fly its
individuals exactly as the optimiser did; every random draw of a run derives from its own seed and launch time."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from nasp_drake import simulate as simulate_command
from nasp_drake.campaign import refine as R
from nasp_drake.campaign.runs import RunRecordError, read_run, simulate_command as command_line
from nasp_drake.gnc.decision import Decision
from nasp_drake.gnc.settings import GncSettings
from nasp_drake.outcome.objectives import TargetOrbit
from nasp_drake.runtime.records import derived_seed
from nasp_drake.simulation.evaluate import evaluate
from nasp_drake.simulation.scenario import AscentScenario

EXAMPLE = "examples/decision_t0_0_reaches_orbit.json"
#: a lateral decision at t0 = -1 h that reaches 120 km (from a launch-window campaign)
LATERAL_INDIVIDUAL = {
    "gamma_1_deg": 21.61806, "gamma_2_deg": 22.997631, "gamma_3_deg": 3.099428, "gamma_4_deg": 0.229171,
    "gamma_5_deg": 0.179139, "gamma_6_deg": 0.115765, "alpha_1_deg": 3.626257, "alpha_2_deg": 1.11079,
    "alpha_3_deg": 2.706439, "pull_up_altitude_km": 50.757018, "cutoff_altitude_km": 78.512542,
    "max_equivalence_ratio": 1.286263, "delta_i0_deg": -24.780231, "steepness": 2.678512, "x_half": 0.666711}


@pytest.fixture(scope="module")
def tables_tm():
    from nasp_drake.model.vehicle.data import load_vehicle
    from nasp_drake.model.vehicle.tables import DEFAULT_TABLE_DIR
    return load_vehicle(DEFAULT_TABLE_DIR)


def test_a_scenario_survives_its_record_exactly():
    s = AscentScenario(launch_time_s=-3600.0, settings=GncSettings(control_law="thesis"), insertion="thesis",
                       target=TargetOrbit()._replace(raan=0.4679312577), take_off_mass_kg=133800.0,
                       empty_mass_kg=58968.0, actuator_bias=(1e-3,) + (0.0,) * 8, failure_rule="thesis")
    assert AscentScenario.from_record(json.loads(json.dumps(s.to_record()))) == s
    with pytest.raises(ValueError, match="does not know: warp_drive"):
        AscentScenario.from_record({**s.to_record(), "warp_drive": 1})


def test_an_older_run_json_is_reconstructed_with_the_thesis_insertion(tmp_path):
    (tmp_path / "run.json").write_text(json.dumps({
        "config": {"lateral": True, "duration_s": 3000.0}, "launch_time_s": 1800.0, "seed": 200,
        "control_law": "thesis", "failure_rule": "strict", "target_orbit": {"raan_rad": 0.5},
        "masses": {"take_off_mass_kg": 133800.0, "empty_mass_kg": 58968.0}, "decision_names": ["a"]}))
    record = read_run(tmp_path)
    s = record.scenario
    assert (s.launch_time_s, s.insertion, s.settings.control_law, s.target.raan, s.duration_s) == (
        1800.0, "thesis", "thesis", 0.5, 3000.0)
    assert record.lateral and record.seed == 200 and "reconstructed" in record.source


def test_a_folder_without_a_run_is_refused_in_one_line(tmp_path):
    with pytest.raises(RunRecordError, match="not a run directory"):
        read_run(tmp_path)


def test_seeds_and_launch_times_draw_independent_refinement_samples():
    lower, upper = np.zeros(4), np.ones(4)
    seeds = {(s, t0): derived_seed("refine-sobol", 2022, s, t0) for s in (100, 200, 300) for t0 in (-7200.0, 3600.0)}
    assert len(set(seeds.values())) == len(seeds)  # no two runs share a scrambling
    a = R.sobol_points(lower, upper, 16, seeds[(100, 3600.0)])
    b = R.sobol_points(lower, upper, 16, seeds[(200, 3600.0)])
    assert not np.allclose(a, b)
    assert derived_seed("refine-sobol", 2022, 100, 3600.0) == seeds[(100, 3600.0)]  # and the same run, the same


def test_tolerance_constraint_and_starts():
    table = pd.DataFrame({"node_error_deg": [0.1, -0.5, 0.2, 3.0], "inclination_error_deg": [0.05, 0.0, 0.2, 0.0],
                          "payload_kg": [4000.0, 6000.0, 5000.0, 7000.0]})
    violation = R.tolerance_violation(0.25, 0.1)
    np.testing.assert_allclose(violation(table), [0.0, 1.0, 1.0, 11.0])
    np.testing.assert_allclose(R.tolerance_violation(0.25, 0.1, lateral=False)(table), [0.0, 0.0, 1.0, 0.0])
    starts, reach = R.tolerance_starts(table, 3, violation)
    assert list(starts["payload_kg"]) == [4000.0, 6000.0, 5000.0] and list(reach) == [False, True, True]


def _lateral_run(tmp_path, scenario, decision):
    run = tmp_path / "t0_-3600s" / "seed_100"
    run.mkdir(parents=True)
    (run / "run.json").write_text(json.dumps({
        "config": {"lateral": True}, "launch_time_s": scenario.launch_time_s, "seed": 100, "lateral": True,
        "scenario": scenario.to_record(), "decision_names": list(decision.to_dict().keys())[:-1]}))
    return run


def test_simulate_from_run_flies_the_runs_own_settings(tmp_path, tables_tm, capsys):
    """A lateral individual (t0 = -1 h, reaches 120 km) of a run made with chapter-8 masses, the thesis insertion
    and a target node of its own: simulate --from-run gives its payload and f2 to 1e-9 (the plain command, with the
    defaults, would not)."""
    decision = Decision(**LATERAL_INDIVIDUAL, lateral=True)
    scenario = AscentScenario(launch_time_s=-3600.0, insertion="thesis", target=TargetOrbit()._replace(
        raan=math.radians(26.81)), take_off_mass_kg=133800.0, empty_mass_kg=58968.0)
    run = _lateral_run(tmp_path, scenario, decision)
    expected = evaluate(decision, scenario, tables_tm)
    vector = tmp_path / "individual.json"
    vector.write_text(json.dumps(decision.to_dict()))
    out = tmp_path / "reflown"
    assert simulate_command.main(["--from-run", str(run), "--decision-vector", str(vector), "--path", "fast",
                                  "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["objectives"]["f2"] == pytest.approx(expected.f2, abs=1e-9)
    assert summary["objectives"]["payload_kg"] == pytest.approx(expected.payload_kg, abs=1e-9)
    assert summary["objectives"]["insertion"] == "thesis" and summary["termination_reason"] == "target_altitude_reached"
    assert expected.payload_kg > 1000.0
    plain = evaluate(decision, AscentScenario(launch_time_s=-3600.0), tables_tm)
    assert abs(plain.payload_kg - expected.payload_kg) > 100.0  # the defaults are another scenario
    assert "reflown" in command_line(run, vector, out=out) and "--from-run" in command_line(run, vector)
    # a flag that would change the run's settings is refused in one line
    with pytest.raises(SystemExit) as exc:
        simulate_command.main(["--from-run", str(run), "--decision-vector", str(vector), "--mass-preset",
                               "thesis-ch4", "--out", str(tmp_path / "x")])
    assert exc.value.code == 2 and "cannot change them" in capsys.readouterr().err


def test_every_optimise_flag_can_come_from_the_toml_file_under_its_own_name(tmp_path):
    from nasp_drake.campaign.optimizer import OptimizeError, config_from_args
    from nasp_drake.optimize import _parse

    conf = tmp_path / "c.toml"
    conf.write_text('out = "x"\npopulation = 8\ngenerations = 2\nduration = 300.0\nlaunch_time = [0, 3600]\n'
                    'insertion = "thesis"\nscheduler = "local:2"\nchunk_size = 4\noverwrite = true\n')
    parser, args = _parse(["--config", str(conf)])
    config, resume = config_from_args(parser, args)
    assert (config.duration_s, config.launch_times, config.insertion, config.population) == (300.0, (0.0, 3600.0),
                                                                                             "thesis", 8)
    assert args.scheduler == "local:2" and args.chunk_size == 4 and args.overwrite and not resume
    # the command line wins over the file
    parser, args = _parse(["--config", str(conf), "--chunk-size", "2", "--population", "10"])
    config, _ = config_from_args(parser, args)
    assert args.chunk_size == 2 and config.population == 10
    conf.write_text('out = "x"\nduration = 300.0\nduration_s = 200.0\n')
    with pytest.raises(OptimizeError, match="not both"):
        config_from_args(*_parse(["--config", str(conf)]))


def test_a_campaign_folder_takes_one_optimize_at_a_time(tmp_path):
    from nasp_drake.campaign.optimizer import CampaignLock, OptimizeError

    with CampaignLock(tmp_path):
        with pytest.raises(OptimizeError, match="in use by another optimize command"):
            with CampaignLock(tmp_path):
                pass
    with CampaignLock(tmp_path):  # released
        pass


def test_a_run_killed_in_its_first_population_does_not_block_the_command(tmp_path):
    from nasp_drake.campaign.optimizer import RunConfig, prepare_out

    skeleton = tmp_path / "t0_0s" / "seed_100" / "generations"
    skeleton.mkdir(parents=True)  # what a SIGKILL during the first population leaves
    prepare_out(RunConfig(out=str(tmp_path), population=8, generations=1), resume=False, overwrite=False)
    assert not skeleton.parent.exists()


@pytest.mark.parametrize("flags, message", [
    (["--population", "1000000000", "--generations", "1"], "--population must be in [5, 100,000]"),
    (["--population", "8", "--generations", "10000000"], "--generations in [1, 1,000,000]"),
])
def test_absurd_sizes_are_refused_with_the_accepted_range(tmp_path, capsys, flags, message):
    from nasp_drake.optimize import main

    with pytest.raises(SystemExit) as exc:
        main(["--out", str(tmp_path / "o"), *flags])
    assert exc.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


@pytest.mark.parametrize("argv, message", [
    (["--scenario", "nominal", "--duration", "1e9"], "--duration must be at most 4000 s for the nominal scenario"),
    (["--scenario", "coast", "--duration", "1e9"], "--duration must be at most 86400 s for the coast scenario"),
    (["--scenario", "nominal", "--delta-i0", "5"], "give --scenario lateral"),
    (["--individual", "balanced", "--scenario", "nominal"], "--individual picks an individual of a run"),
])
def test_simulate_refuses_in_one_line_before_it_flies(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        simulate_command.main(argv + ["--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and message in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()  # nothing created for a refused command


def test_simulate_keeps_the_results_of_a_used_out_folder(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    with pytest.raises(SystemExit) as exc:
        simulate_command.main(["--scenario", "coast", "--duration", "1", "--out", str(out)])
    assert exc.value.code == 2 and "already holds results" in capsys.readouterr().err
    assert (out / "summary.json").read_text() == "{}"


def test_optimize_refuses_cluster_flags_without_a_cluster(tmp_path, capsys):
    from nasp_drake.optimize import main

    with pytest.raises(SystemExit) as exc:
        main(["--out", str(tmp_path / "o"), "--population", "8", "--generations", "1", "--chunk-size", "0"])
    assert exc.value.code == 2 and "--chunk-size applies to a Dask cluster" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--param", "mass", "--levels", "1e9"], "mass level 1e+09 percent is outside the accepted range [-50, 50]"),
    (["--param", "heading", "--levels", "1e6"], "outside the accepted range [-180, 180] deg"),
    (["--param", "elevon_bias", "--scheduler", "bogus"], "--scheduler 'bogus': expected a Dask scheduler address"),
    (["--param", "elevon_bias", "--scheduler", "local:0"], "local:N with N >= 1"),
])
def test_sweep_refuses_absurd_levels_and_schedulers_in_one_line(tmp_path, capsys, argv, message):
    from sensitivity.sweep import main

    with pytest.raises(SystemExit) as exc:
        main(argv + ["--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and message in err


def test_an_interrupted_sobol_sample_keeps_its_points_and_the_same_command_continues_it(tmp_path, monkeypatch):
    flown = []

    def fake(problem, points):
        flown.append(len(points))
        if len(flown) == 1:
            R.INTERRUPTED = True  # Ctrl-C while the first chunk flies
        return pd.DataFrame({"x": points[:, 0], "f1": 0.5, "f2": 0.5})

    monkeypatch.setattr(R, "evaluate_points", fake)
    monkeypatch.setattr("nasp_drake.campaign.problem.batch_chunk", lambda: 4)
    points = R.sobol_points(np.zeros(2), np.ones(2), 10, 7)
    try:
        with pytest.raises(R.RefineInterrupted, match="4 of 10 Sobol points"):
            R._sobol_sample(tmp_path, None, points, "thesis", 7, quiet=True)
    finally:
        R.INTERRUPTED = False
    assert len(pd.read_csv(tmp_path / "refine_sobol.partial.csv")) == 4
    table = R._sobol_sample(tmp_path, None, points, "thesis", 7, quiet=True)
    assert flown == [4, 4, 2] and np.allclose(table["x"], points[:, 0])  # the first chunk is not flown again
    assert len(R._sobol_sample(tmp_path, None, points, "thesis", 8, quiet=True)) == 10  # another seed: a new sample


@pytest.mark.parametrize("kind", ["longitudinal", "lateral", "thesis-law"])
def test_a_runs_individual_flies_again_with_its_payload_and_f2_from_every_command(tmp_path, tables_tm, kind):
    """simulate --from-run and sweep --from-run (level 0) give a run's own payload and f2 to 1e-9, for a
    longitudinal, a lateral and a thesis-law run (each with settings that are not the commands' defaults)."""
    from sensitivity.sweep import main as sweep_main

    if kind == "lateral":
        decision = Decision(**LATERAL_INDIVIDUAL, lateral=True)
        scenario = AscentScenario(launch_time_s=-3600.0, target=TargetOrbit()._replace(raan=math.radians(26.81)))
    else:
        decision = Decision.from_json(EXAMPLE)
        scenario = AscentScenario(take_off_mass_kg=136079.0, empty_mass_kg=59968.0, insertion="thesis",
                                  settings=GncSettings(control_law="thesis" if kind == "thesis-law" else "robust"))
    run = tmp_path / "run"
    run.mkdir()
    from nasp_drake.gnc.decision import LATERAL_NAMES, LONGITUDINAL_NAMES
    names = list(LATERAL_NAMES if decision.lateral else LONGITUDINAL_NAMES)
    (run / "run.json").write_text(json.dumps({"config": {"lateral": decision.lateral}, "seed": 100,
                                              "launch_time_s": scenario.launch_time_s, "lateral": decision.lateral,
                                              "scenario": scenario.to_record(), "decision_names": names}))
    expected = evaluate(decision, scenario, tables_tm)
    assert expected.termination_reason == "target_altitude_reached" and expected.payload_kg > 0.0
    (run / "individuals.json").write_text(json.dumps({"balanced": {"decision": decision.to_dict()}}))
    out = tmp_path / "simulated"
    assert simulate_command.main(["--from-run", str(run), "--individual", "balanced", "--path", "fast", "--out",
                                  str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())["objectives"]
    assert summary["payload_kg"] == pytest.approx(expected.payload_kg, abs=1e-9)
    assert summary["f2"] == pytest.approx(expected.f2, abs=1e-9)
    swept = tmp_path / "swept"
    assert sweep_main(["--from-run", str(run), "--individual", "balanced", "--param", "elevon_bias", "--levels", "0",
                       "--out", str(swept), "--quiet", "--workers", "1"]) in (0, None)
    row = pd.read_csv(swept / "sweep.csv").iloc[0]
    assert row["payload_kg"] == pytest.approx(expected.payload_kg, abs=1e-9)
    assert row["f2"] == pytest.approx(expected.f2, abs=1e-9)


def test_every_random_draw_of_an_optimisation_derives_from_its_seed_and_launch_time():
    from nasp_drake.campaign.optimizer import run_seed

    draws = {(s, t0, d): run_seed(s, t0, d) for s in (100, 200) for t0 in (0.0, 1800.0, 3600.0)
             for d in ("population", "algorithm")}
    assert len(set(draws.values())) == len(draws)  # launch times of one seed no longer share a first population
    assert run_seed(100, 1800.0, "population") == draws[(100, 1800.0, "population")]


def test_sweep_takes_the_masses_law_and_insertion_and_refuses_them_beside_a_run(tmp_path, capsys):
    from sensitivity.sweep import main

    out = tmp_path / "s"
    main(["--param", "elevon_bias", "--levels", "0", "--duration", "2", "--mass-preset", "thesis-ch4",
          "--control-law", "thesis", "--insertion", "thesis", "--out", str(out), "--quiet", "--workers", "1"])
    record = json.loads((out / "run.json").read_text())["scenario"]
    assert (record["take_off_mass_kg"], record["settings"]["control_law"], record["insertion"]) == (
        136079.0, "thesis", "thesis")
    run = tmp_path / "run"
    run.mkdir()
    (run / "run.json").write_text(json.dumps({"scenario": AscentScenario().to_record(), "decision_names": []}))
    (run / "individuals.json").write_text(json.dumps({"balanced": {"decision": Decision.from_json(EXAMPLE).to_dict()}}))
    with pytest.raises(SystemExit) as exc:
        main(["--from-run", str(run), "--param", "mass", "--control-law", "thesis", "--out", str(tmp_path / "t")])
    assert exc.value.code == 2 and "--control-law cannot change them" in capsys.readouterr().err


def test_an_interrupted_local_refinement_keeps_its_polls_and_the_same_command_retraces_them(tmp_path, monkeypatch):
    """The compass search's flown points are kept as they finish; run again, the search retraces the finished
    polls from the memo without flying them and ends where the uninterrupted search ends, with the same log."""
    class Problem:
        names = ("a", "b")

    flown, interrupt_at = [], [None]

    def fake(problem, points):
        flown.append(len(points))
        if len(flown) == interrupt_at[0]:
            R.INTERRUPTED = True  # Ctrl-C while the second poll flies
        x = np.atleast_2d(points)
        f1 = 0.3 + (x[:, 0] - 0.37) ** 2 + 2.0 * (x[:, 1] - 0.61) ** 2 + 1e-13 * np.pi  # not a round decimal
        return pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "f1": f1, "f2": 0.0, "failed": False,
                             "termination_reason": R.TARGET_ALTITUDE_REASON})

    monkeypatch.setattr(R, "evaluate_points", fake)
    lo, hi, x0 = np.zeros(2), np.ones(2), np.array([0.1, 0.9])

    def search(memo=None):
        log = []
        x, best = R.compass_search(Problem(), x0, 1.0, lo, hi, max_polls=12, log=log,
                                   evaluate=None if memo is None else memo.evaluate)
        return x, best, pd.concat(log, ignore_index=True)

    R.INTERRUPTED = False
    x_ref, best_ref, log_ref = search()
    n_ref = sum(flown)
    flown.clear()
    interrupt_at[0] = 3
    path = tmp_path / "refine_local.partial.csv"
    try:
        with pytest.raises(R.RefineInterrupted, match="finished polls are kept"):
            search(R.LocalMemo(Problem(), path, "key-1"))
    finally:
        R.INTERRUPTED = False
    kept = len(pd.read_csv(path))
    assert kept == sum(flown) and kept > 1 + 4  # the start and the two polls that finished (a point polled twice once)
    flown.clear()
    interrupt_at[0] = None
    memo = R.LocalMemo(Problem(), path, "key-1")
    x, best, log = search(memo)
    distinct = len(log_ref.drop_duplicates(subset=["a", "b"]))  # the memo flies a point polled twice once
    assert sum(flown) == distinct - kept and memo.reused >= kept  # nothing finished is flown again
    assert np.array_equal(x, x_ref) and best == best_ref
    pd.testing.assert_frame_equal(log[log_ref.columns].reset_index(drop=True), log_ref, check_dtype=False)
    flown.clear()
    search(R.LocalMemo(Problem(), path, "key-2"))  # another run key: the memo is not trusted
    assert sum(flown) == distinct and n_ref >= distinct
