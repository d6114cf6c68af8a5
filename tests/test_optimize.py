"""python -m nasp_drake.optimize on synthetic tables: files, determinism, resume, errors."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from nasp_drake.campaign.pareto import non_dominated, select_individuals
from nasp_drake.optimize import main
from nasp_drake.campaign.problem import AscentProblem, resolve_bounds
from synthetic import write_synthetic_table_dir


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    path = tmp_path_factory.mktemp("tables")
    return write_synthetic_table_dir(path)


def run(out, tables, *extra):
    # 60 s ascents: the files, the determinism and the resume do not need whole ascents
    return main(["--out", str(out), "--population", "8", "--generations", "2", "--tables", str(tables), "--quiet",
                 "--duration", "60", *extra])


def test_tiny_run_writes_every_file_and_is_reproducible(tmp_path, tables):
    assert run(tmp_path / "a", tables) == 0
    run_dir = tmp_path / "a" / "t0_0s" / "seed_100"
    for name in ("run.json", "checkpoint.pkl", "front.csv", "infeasible.csv", "individuals.json", "pareto.png",
                 "convergence.png",
                 "altitude_velocity.png", "kepler.png", "generations/gen_0000.csv", "generations/gen_0002.csv"):
        assert (run_dir / name).exists(), name
    meta = json.loads((run_dir / "run.json").read_text())
    assert meta["seed"] == 100 and meta["finished_unix"] >= meta["started_unix"] and meta["versions"]["pygmo"]
    gen = pd.read_csv(run_dir / "generations" / "gen_0002.csv")
    assert len(gen) == 8 and {"gamma_1_deg", "f1", "f2", "termination_reason", "failed",
                              "failure_reason"} <= set(gen.columns)
    # survivors keep their recorded outcome: a vector inside the bounds is never reported invalid
    assert (gen["termination_reason"] != "invalid_decision").all()
    assert run(tmp_path / "b", tables) == 0
    front_a = pd.read_csv(run_dir / "front.csv")
    front_b = pd.read_csv(tmp_path / "b" / "t0_0s" / "seed_100" / "front.csv")
    pd.testing.assert_frame_equal(front_a, front_b)


def test_resume_extends_a_finished_run_and_equals_the_uninterrupted_run(tmp_path, tables):
    assert run(tmp_path / "full", tables) == 0
    # a finished 1-generation run, extended to 2 generations: the algorithm state continues
    assert main(["--out", str(tmp_path / "cut"), "--population", "8", "--generations", "1", "--tables", str(tables),
                 "--quiet", "--duration", "60"]) == 0
    assert main(["--resume", str(tmp_path / "cut"), "--generations", "2", "--quiet"]) == 0
    a = pd.read_csv(tmp_path / "full" / "t0_0s" / "seed_100" / "generations" / "gen_0002.csv")
    b = pd.read_csv(tmp_path / "cut" / "t0_0s" / "seed_100" / "generations" / "gen_0002.csv")
    pd.testing.assert_frame_equal(a, b)
    for name in ("front.csv", "individuals.json"):
        assert (tmp_path / "full" / "t0_0s" / "seed_100" / name).read_text() == \
            (tmp_path / "cut" / "t0_0s" / "seed_100" / name).read_text(), name
    meta = json.loads((tmp_path / "cut" / "t0_0s" / "seed_100" / "run.json").read_text())
    assert meta["config"]["generations"] == 2 and meta["finished_unix"] is not None


def test_ctrl_c_in_a_batch_generation_leaves_a_resumable_checkpoint(tmp_path, tables, monkeypatch, capsys):
    """The default moead_gen flies each generation as batches; a Ctrl-C inside one discards that generation."""
    import os
    import signal

    import nasp_drake.campaign.problem as P
    real, calls = P.evaluate_batch, []

    def batch_then_press_ctrl_c(*a, **k):
        calls.append(1)
        if len(calls) == 3:  # the batch of generation 2 (1: the initial population, 2: generation 1)
            os.kill(os.getpid(), signal.SIGINT)
        return real(*a, **k)

    monkeypatch.setattr(P, "evaluate_batch", batch_then_press_ctrl_c)
    code = main(["--out", str(tmp_path / "cut"), "--population", "8", "--generations", "2", "--tables", str(tables),
                 "--duration", "60"])
    err = capsys.readouterr().err
    assert code == 130 and "keeps its checkpoint after generation 1" in err and "--resume" in err
    assert not (tmp_path / "cut" / "t0_0s" / "seed_100" / "generations" / "gen_0002.csv").exists()
    monkeypatch.setattr(P, "evaluate_batch", real)
    assert main(["--resume", str(tmp_path / "cut"), "--quiet"]) == 0
    assert run(tmp_path / "full", tables) == 0
    pd.testing.assert_frame_equal(
        pd.read_csv(tmp_path / "full" / "t0_0s" / "seed_100" / "generations" / "gen_0002.csv"),
        pd.read_csv(tmp_path / "cut" / "t0_0s" / "seed_100" / "generations" / "gen_0002.csv"))


def test_ctrl_c_stops_within_an_ascent_and_leaves_a_resumable_checkpoint(tmp_path, tables, monkeypatch, capsys):
    import os
    import signal

    import nasp_drake.campaign.problem as P
    real, calls = P.evaluate, []

    def evaluate_then_press_ctrl_c(*a, **k):
        calls.append(1)
        if len(calls) == 12:  # inside generation 1 (the initial population is 8 ascents)
            os.kill(os.getpid(), signal.SIGINT)
        return real(*a, **k)

    monkeypatch.setattr(P, "evaluate", evaluate_then_press_ctrl_c)
    code = main(["--out", str(tmp_path / "cut"), "--population", "8", "--generations", "2", "--tables", str(tables),
                 "--duration", "60", "--algorithm", "moead"])  # one ascent at a time: the Ctrl-C lands in an ascent
    err = capsys.readouterr().err
    assert code == 130 and "keeps its checkpoint after generation 1" in err and "--resume" in err
    assert len(calls) <= 13  # stopped within one ascent of the Ctrl-C
    assert not (tmp_path / "cut" / "t0_0s" / "seed_100" / "generations" / "gen_0002.csv").exists()
    monkeypatch.setattr(P, "evaluate", real)
    assert main(["--resume", str(tmp_path / "cut"), "--quiet"]) == 0
    assert run(tmp_path / "full", tables, "--algorithm", "moead") == 0
    pd.testing.assert_frame_equal(
        pd.read_csv(tmp_path / "full" / "t0_0s" / "seed_100" / "generations" / "gen_0002.csv"),
        pd.read_csv(tmp_path / "cut" / "t0_0s" / "seed_100" / "generations" / "gen_0002.csv"))


def test_a_used_folder_is_refused_and_overwrite_leaves_no_leftovers(tmp_path, tables, capsys):
    assert main(["--out", str(tmp_path), "--population", "8", "--generations", "2", "--tables", str(tables),
                 "--quiet", "--duration", "60"]) == 0
    with pytest.raises(SystemExit) as exc:
        run(tmp_path, tables)
    assert exc.value.code == 2 and "already holds runs" in capsys.readouterr().err
    assert main(["--out", str(tmp_path), "--population", "8", "--generations", "1", "--tables", str(tables),
                 "--quiet", "--overwrite", "--duration", "60"]) == 0
    gens = sorted(p.name for p in (tmp_path / "t0_0s" / "seed_100" / "generations").glob("gen_*.csv"))
    assert gens == ["gen_0000.csv", "gen_0001.csv"]


@pytest.mark.parametrize("flags", [["--population", "30"], ["--seeds", "1"], ["--lateral"], ["--overwrite"],
                                   ["--launch-time", "600"]])
def test_resume_refuses_flags_that_would_change_the_stored_run(tmp_path, tables, flags, capsys):
    assert run(tmp_path, tables) == 0
    with pytest.raises(SystemExit) as exc:
        main(["--resume", str(tmp_path), "--generations", "5", *flags])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and flags[0] in err and "cannot change" in err and err.count("\n") == 1
    with pytest.raises(SystemExit):
        main(["--resume", str(tmp_path), "--generations", "1"])  # fewer than it has
    assert "already has 2 generations" in capsys.readouterr().err


def test_front_holds_distinct_feasible_individuals_and_the_selection_never_repeats_one():
    from nasp_drake.campaign.pareto import pareto_front
    names = ["g"]
    table = pd.DataFrame({"g": [1.0, 1.0, 2.0, 3.0, 4.0], "f1": [0.3, 0.3, 0.2, 1.0, 0.25],
                          "f2": [0.1, 0.1, 0.2, 1.0, 0.05], "failed": [False, False, False, True, True]})
    front = pareto_front(table, names)
    assert list(front["g"]) == [2.0, 1.0]  # the duplicate once, the failed ones (even a "better" one) never
    chosen = select_individuals(table, names)
    # two members: no interior knee; the balanced choice is the most accurate end (the report's selection rule)
    assert chosen["efficient"]["g"] == 2.0 and chosen["accurate"]["g"] == 1.0 and chosen["balanced"] == "accurate"
    single = select_individuals(table.iloc[[0, 1, 3]], names)
    assert single["efficient"]["g"] == 1.0 and single["accurate"] == single["balanced"] == "efficient"
    assert select_individuals(table[table["failed"]], names) == {}


def test_a_failing_mock_run_is_an_error_that_says_how_to_give_the_raan(tables):
    from nasp_drake.campaign import optimizer as O
    from nasp_drake.simulation.scenario import AscentScenario
    # the real mock run on real tables ends on the alpha limit; here the same outcome on a short
    # scenario: 20 s cannot reach 120 km, so the mock run does not reach orbit
    scenario = AscentScenario(duration_s=20.0)
    with pytest.raises(O.OptimizeError, match=r"does not reach orbit: it ends on time_limit.*--target-raan-deg.*"
                                              r"--mock-decision-vector"):
        O.target_raan_from_mock_run(scenario, tables)


def test_bad_input_gets_a_one_line_error(tmp_path, tables):
    cmd = [sys.executable, "-m", "nasp_drake.optimize", "--out", str(tmp_path / "x"), "--tables", str(tables)]
    proc = subprocess.run(cmd + ["--algorithm", "nsga2"], capture_output=True, text=True)
    assert proc.returncode == 2 and "invalid choice: 'nsga2'" in proc.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("population = [")
    proc = subprocess.run(cmd + ["--config", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2 and "cannot read config file" in proc.stderr
    conf = tmp_path / "c.toml"
    conf.write_text('population = 8\ngenerations = 1\n[bound_overrides]\ngamma_1_deg = [30.0, 10.0]\n')
    proc = subprocess.run(cmd + ["--config", str(conf)], capture_output=True, text=True)
    assert proc.returncode == 2 and "lower > upper" in proc.stderr and "gamma_1_deg" in proc.stderr
    proc = subprocess.run(cmd + ["--bounds", "table-9.9"], capture_output=True, text=True)
    assert proc.returncode == 2 and "unknown bounds preset" in proc.stderr


def test_problem_pickles_without_its_tables_and_bounds_follow_the_presets(tables):
    import pickle
    problem = AscentProblem(table_dir=tables)
    assert problem.vehicle is not None
    clone = pickle.loads(pickle.dumps(problem))
    assert clone._vehicle is None and clone.names == problem.names
    names, lo, hi = resolve_bounds("table-8.9", lateral=True)
    assert names[-3:] == ("delta_i0_deg", "steepness", "x_half") and lo[-3] == -45.0 and hi[9] == 55.0


def test_front_and_selected_individuals():
    f = np.array([[0.2, 0.5], [0.3, 0.1], [0.25, 0.6], [0.5, 0.05], [0.26, 0.2]])
    assert non_dominated(f).tolist() == [True, True, False, True, True]
    table = pd.DataFrame({"f1": f[:, 0], "f2": f[:, 1], "failed": [False] * 5})
    chosen = select_individuals(table)
    assert chosen["efficient"]["f1"] == 0.2 and chosen["accurate"]["f2"] == 0.05
    assert chosen["balanced"]["f1"] in (0.26, 0.3)


# ---------------------------------------------------------------- bad input (issue 15): one line, exit 2


def _refused(capsys, argv, *needles):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


@pytest.mark.parametrize("toml,needles", [
    ('population = "16"', ("population = '16' is not a whole number",)),
    ("population = 16.5", ("population = 16.5 is not a whole number",)),
    ("seeds = 100", ("seeds = 100 is not a non-empty list",)),
    ("lateral = \"no\"", ("lateral = 'no' is not true or false",)),
    ("launch_times = 0", ("launch_times = 0 is not a non-empty list",)),
    ("[bound_overrides]\ngamma_1_deg = 20", ("bounds of gamma_1_deg must be a pair of numbers",)),
    ("[bound_overrides]\ngamma_1_deg = [0, 400]", ("gamma_1_deg [0, 400]", "meaningful range [-90, 90]")),
    ("lateral = true\n[bound_overrides]\nsteepness = [0, 5]", ("steepness [0, 5]", "(0, 100]")),
    ("lateral = true\n[bound_overrides]\nsteepness = [-3, -1]", ("steepness", "(0, 100]")),
])
def test_bad_toml_settings_are_named_with_what_is_accepted(tmp_path, tables, capsys, toml, needles):
    conf = tmp_path / "c.toml"
    conf.write_text("generations = 1\n" + toml + "\n")
    _refused(capsys, ["--config", str(conf), "--out", str(tmp_path / "o"), "--tables", str(tables)], *needles)


@pytest.mark.parametrize("flags,needles", [
    (["--launch-time", "nan"], ("launch times must be finite and within +-86400 s",)),
    (["--launch-time", "inf"], ("launch times must be finite",)),
    (["--launch-time", "1e12"], ("launch times must be finite and within", "1000000000000.0")),
    (["--seeds", "-1"], ("seeds must lie in [0, 2^32)", "[-1]")),
    (["--lateral", "--target-raan-deg", "nan"], ("--target-raan-deg must be a finite angle in [0, 360)",)),
    (["--lateral", "--target-raan-deg", "400"], ("--target-raan-deg must be a finite angle in [0, 360)",)),
    (["--population", "3"], ("--population must be at least 5",)),
    (["--generations", "0"], ("--generations must be at least 1",)),
])
def test_bad_flags_get_one_line(tmp_path, tables, capsys, flags, needles):
    _refused(capsys, ["--out", str(tmp_path / "o"), "--population", "8", "--generations", "1", "--tables", str(tables),
                      *flags], *needles)


def test_out_naming_a_file_or_a_read_only_folder_is_refused(tmp_path, tables, capsys):
    import os
    afile = tmp_path / "file.txt"
    afile.write_text("x")
    _refused(capsys, ["--out", str(afile), "--population", "8", "--generations", "1", "--tables", str(tables)],
             "is a file, not a folder")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who can write a read-only folder (root)")
        _refused(capsys, ["--out", str(locked / "o"), "--population", "8", "--generations", "1", "--tables",
                          str(tables)], "cannot be written")
    finally:
        locked.chmod(0o755)


def test_missing_tables_and_thesis_scale_without_asking_are_refused(tmp_path, tables, capsys):
    _refused(capsys, ["--out", str(tmp_path / "o"), "--population", "8", "--generations", "1", "--tables",
                      str(tmp_path / "nowhere")], "no such folder")
    _refused(capsys, ["--out", str(tmp_path / "o"), "--tables", str(tables)], "thesis scale", "150,300 ascents",
                   "--thesis-scale", "--population 24 --generations 3")
    assert not (tmp_path / "o").exists()
