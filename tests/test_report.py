"""The launch-window report and the front refinement on small campaigns laid out as optimize writes them."""

import json

import numpy as np
import pandas as pd
import pytest

from nasp_drake import refine as refine_command
from nasp_drake import report as report_command
from nasp_drake.campaign import refine as R
from nasp_drake.campaign import report
from nasp_drake.gnc.decision import LONGITUDINAL_NAMES
from nasp_drake.simulation.scenario import AscentScenario

EXAMPLE = "examples/decision_t0_0_reaches_orbit.json"


def _individual(rng, reason, f1, f2, payload, failed=False, node=0.0, incl=0.0):
    example = json.loads(open(EXAMPLE).read())  # a decision in its domain, moved a little: distinct individuals
    row = {n: float(example[n]) * (1.0 + 0.01 * rng.uniform(-1, 1)) for n in LONGITUDINAL_NAMES}
    row.update(f1=f1, f2=f2, termination_reason=reason, payload_kg=payload, final_altitude_m=120e3, failed=failed,
               node_error_deg=node, inclination_error_deg=incl, exact_orbit_payload_kg=payload - 100.0,
               perigee_altitude_m=120e3)
    return row


def _write_run(root, t0, seed, rows_per_gen, finished):
    run = root / f"t0_{t0:g}s" / f"seed_{seed}"
    (run / "generations").mkdir(parents=True)
    meta = {"config": {"lateral": False}, "launch_time_s": t0, "seed": seed, "decision_names": list(LONGITUDINAL_NAMES),
            "finished_unix": 1.0 if finished else None}
    (run / "run.json").write_text(json.dumps(meta))
    for g, rows in enumerate(rows_per_gen):
        pd.DataFrame(rows).to_csv(run / "generations" / f"gen_{g:04d}.csv", index=False)
    if finished:
        pd.DataFrame(rows_per_gen[-1]).to_csv(run / "front.csv", index=False)
    return run


def test_report_of_a_finished_and_an_interrupted_launch_time(tmp_path):
    rng = np.random.default_rng(1)
    good = [_individual(rng, "target_altitude_reached", f1, f2, p, incl=i) for f1, f2, p, i in
            ((0.90, 0.030, 7600.0, 0.3), (0.92, 0.010, 6100.0, 0.05), (0.97, 0.008, 2300.0, -0.02))]
    bad = [_individual(rng, "time_limit", 0.5, 0.9, 0.0, failed=True),
           _individual(rng, "target_altitude_reached", 0.80, 0.001, 0.0, failed=True)]  # flagged: never selected
    _write_run(tmp_path, 0.0, 100, [bad, good + bad], finished=True)
    _write_run(tmp_path, 3600.0, 100, [bad, [good[1]] + bad], finished=False)  # interrupted: no front.csv
    out = report.build_report(tmp_path, simulate=False, quiet=True)
    payload = out["payload"].set_index("launch_time_s")
    # the selection: the most payload within the tolerances (a longitudinal run: |inclination error| <= 0.1 deg);
    # the 7,600 kg ascent is 0.3 deg off the target inclination
    assert payload.loc[0.0, "within_tolerance"] == 2
    assert payload.loc[0.0, "selected_payload_kg"] == 6100.0
    assert payload.loc[0.0, "selected_exact_orbit_payload_kg"] == 6000.0
    assert payload.loc[0.0, "best_payload_kg"] == 7600.0 and payload.loc[0.0, "best_payload_f2"] == 0.030
    # beside it the thesis's selection: the knee of the front members with f2 <= 0.02 (fewer than three: the most
    # accurate, the 0.97 one)
    assert payload.loc[0.0, "accurate"] == 2 and payload.loc[0.0, "thesis_knee_payload_kg"] == 2300.0
    assert payload.loc[0.0, "feasible"] == 3  # the failed one at 120 km does not count
    assert payload.loc[3600.0, "selected_payload_kg"] == 6100.0
    assert payload.loc[3600.0, "payload_cost_kg"] == 0.0
    # a wider inclination tolerance admits the 7,600 kg ascent
    wide = report.build_report(tmp_path, simulate=False, quiet=True, inclination_tolerance_deg=0.5)
    assert wide["payload"].set_index("launch_time_s").loc[0.0, "selected_payload_kg"] == 7600.0
    runs = out["runs"].set_index("launch_time_s")
    assert runs.loc[0.0, "state"] == "finished" and runs.loc[3600.0, "state"] == "interrupted"
    text = (tmp_path / "report" / "report.md").read_text()
    assert "| 0 | 100 | finished | 1 | no |" in text and "| 3600 | 100 | interrupted | 1 | no |" in text
    assert "5,106" in text and "3,426" in text  # thesis Table 8.15 beside ours
    # each selection's decision vector and the command that flies it again with its run's settings
    assert (tmp_path / "report" / "selected_t0_0s.json").exists()
    assert "python -m nasp_drake.simulate --from-run" in text
    for name in ("payload.csv", "budget.csv", "raan_comparison.csv", "fronts.png", "payload_vs_launch_time.png",
                 "raan_comparison.png", "budget.png", "altitude_velocity.png"):
        assert (tmp_path / "report" / name).exists(), name


def test_report_refuses_tolerances_outside_their_range(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        report_command.main([str(tmp_path), "--node-tolerance-deg", "0"])
    assert exc.value.code == 2 and "--node-tolerance-deg must be in (0, 180]" in capsys.readouterr().err


def test_report_of_a_launch_time_without_feasible_individuals(tmp_path):
    rng = np.random.default_rng(2)
    _write_run(tmp_path, -7200.0, 100, [[_individual(rng, "alpha_above_maximum", 1.0, 1.0, 0.0, failed=True)]], True)
    out = report.build_report(tmp_path, simulate=False, quiet=True)
    assert np.isnan(out["payload"]["selected_payload_kg"].iloc[0])
    assert "| -7200 | 0 / 1 | 0 | - |" in (tmp_path / "report" / "report.md").read_text()


def test_report_refuses_a_folder_without_runs(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        report_command.main([str(tmp_path)])
    assert exc.value.code == 2
    assert "holds no run" in capsys.readouterr().err


def test_sobol_points_fill_the_box():
    lo, hi = np.array([0.0, -1.0, 10.0]), np.array([1.0, 4.0, 10.0])
    p = R.sobol_points(lo, hi, 64, seed=3)
    assert p.shape == (64, 3) and np.all(p >= lo) and np.all(p <= hi)
    assert np.all(p[:, 2] == 10.0)
    # a scrambled Sobol sample stratifies each axis: every eighth of [0, 1] holds 8 of the 64 points
    counts = np.histogram(p[:, 0], bins=8, range=(0, 1))[0]
    assert np.all(counts == 8)


class _Problem:
    names = ("a", "b")


def test_thesis_box_of_a_launch_time_table_8_14_does_not_refine_keeps_the_run_bounds():
    import types

    names = ("pull_up_altitude_km", "delta_i0_deg", "steepness", "x_half")
    problem = types.SimpleNamespace(names=names, lateral=True, lower=np.array([40.0, -45.0, 2.0, 0.1]),
                                    upper=np.array([60.0, 45.0, 5.0, 0.9]),
                                    scenario=types.SimpleNamespace(launch_time_s=600.0))
    lo, hi = R.thesis_box(problem)
    np.testing.assert_allclose(lo, [47.5, -45.0, 2.0, 0.1])  # Table 8.13's pull-up, the run's lateral bounds
    np.testing.assert_allclose(hi, [49.8, 45.0, 5.0, 0.9])
    problem.scenario.launch_time_s = -7200.0  # Table 8.14: [-44.9, -25], b in [-3, -2], x_half [0.7, 0.9]
    lo, hi = R.thesis_box(problem)
    np.testing.assert_allclose(lo, [47.5, -44.9, 2.0, 0.7])
    np.testing.assert_allclose(hi, [49.8, -25.0, 3.0, 0.9])


def test_derived_box_is_the_thesis_rule():
    table = pd.DataFrame({"a": [1.0, 2.0, 9.0], "b": [0.0, 1.0, 3.0],
                          "termination_reason": ["target_altitude_reached", "target_altitude_reached", "time_limit"]})
    lo, hi = R.derived_box(_Problem(), table)
    np.testing.assert_allclose(lo, [0.9, 0.0 - 0.1])
    np.testing.assert_allclose(hi, [2.1, 1.1])
    with pytest.raises(R.RefineError, match="reached the target altitude"):
        R.derived_box(_Problem(), table.assign(termination_reason="time_limit"))


def test_compass_search_finds_the_constrained_minimum(monkeypatch):
    """f1 = |x - c|^2 with the constraint f2 = x_0 <= 0.5: the search ends at (0.5, c_1), not at c."""
    c = np.array([0.8, 0.3])

    def fake(problem, points):
        points = np.atleast_2d(points)
        return pd.DataFrame({"a": points[:, 0], "b": points[:, 1], "f1": ((points - c) ** 2).sum(axis=1),
                             "f2": points[:, 0], "termination_reason": "target_altitude_reached", "failed": False})

    monkeypatch.setattr(R, "evaluate_points", fake)
    log = []
    x, best = R.compass_search(_Problem(), [0.1, 0.9], 0.5, np.zeros(2), np.ones(2), max_polls=200, step0=0.05,
                               min_step=1e-4, log=log)
    assert x[0] == pytest.approx(0.5, abs=2e-4) and x[1] == pytest.approx(0.3, abs=2e-4)
    assert best == pytest.approx(0.09, abs=1e-3)
    assert sum(len(t) for t in log) > 10


def test_compass_search_in_reach_mode_first_meets_the_cap_then_minimises_f1(monkeypatch):
    """Start at f2 = x_0 = 0.9 above the cap 0.5: a plain search has nothing feasible to improve on and stays;
    the reach search walks x_0 down to the cap and then finds the constrained minimum (0.5, c_1)."""
    c = np.array([0.8, 0.3])

    def fake(problem, points):
        points = np.atleast_2d(points)
        return pd.DataFrame({"a": points[:, 0], "b": points[:, 1], "f1": ((points - c) ** 2).sum(axis=1) / 2,
                             "f2": points[:, 0], "termination_reason": "target_altitude_reached", "failed": False})

    monkeypatch.setattr(R, "evaluate_points", fake)
    x, best = R.compass_search(_Problem(), [0.9, 0.9], 0.5, np.zeros(2), np.ones(2), max_polls=300, step0=0.05,
                               min_step=1e-4)
    assert best == np.inf and list(x) == [0.9, 0.9]
    x, best = R.compass_search(_Problem(), [0.9, 0.9], 0.5, np.zeros(2), np.ones(2), max_polls=300, step0=0.05,
                               min_step=1e-4, reach=True)
    assert x[0] == pytest.approx(0.5, abs=2e-4) and x[1] == pytest.approx(0.3, abs=2e-4)
    assert best == pytest.approx(0.045, abs=1e-3)


def test_local_starts_prefer_accurate_members_and_fill_with_the_most_accurate_others():
    front = pd.DataFrame({"f1": [0.1, 0.2, 0.3, 0.4, 0.5], "f2": [0.30, 0.10, 0.015, 0.05, 0.01]})
    starts, caps, reach = R.local_starts(front, 3, 0.02)
    assert list(starts["f2"]) == [0.015, 0.01, 0.05]  # both accurate ones, then the most accurate other
    np.testing.assert_allclose(caps, [0.015, 0.01, 0.02])
    assert list(reach) == [False, False, True]
    starts, caps, reach = R.local_starts(front, 3, None)  # spread along the front, own caps
    assert list(starts["f1"]) == [0.1, 0.3, 0.5] and not reach.any()
    np.testing.assert_allclose(caps, [0.30, 0.015, 0.01])


def test_report_flies_the_selected_individual_and_its_budget_closes(tmp_path):
    """The example vector (TM data) as the one feasible individual of a run: the report flies it again on the
    fast path (mass preset of its run.json) and its delta-V budget closes to the speed after circularisation."""
    x = json.loads(open(EXAMPLE).read())
    row = {n: float(x[n]) for n in LONGITUDINAL_NAMES}
    row.update(f1=0.97, f2=0.0106, termination_reason="target_altitude_reached", payload_kg=2470.0, failed=False)
    run = _write_run(tmp_path, 0.0, 100, [[row]], finished=True)
    meta = json.loads((run / "run.json").read_text())
    meta["masses"] = {"preset": "thesis-ch4", "take_off_mass_kg": 136079.0, "empty_mass_kg": 59968.0}
    meta["scenario"] = AscentScenario(take_off_mass_kg=136079.0, empty_mass_kg=59968.0).to_record()  # as optimize records
    (run / "run.json").write_text(json.dumps(meta))
    # its CSV row predates the accuracy columns: the report flies it for them; the example is a longitudinal
    # decision 1.5 deg off the target inclination, so a 2 deg tolerance selects it
    out = report.build_report(tmp_path, simulate=True, quiet=True, inclination_tolerance_deg=2.0)
    p = out["payload"].iloc[0]
    assert p["reflown_reason"] == "target_altitude_reached" and p["reflown_payload_kg"] > 0.0
    assert p["inclination_error_deg"] == pytest.approx(-1.54, abs=0.01) and p["perigee_km"] == pytest.approx(120.0, abs=0.1)
    b = out["budget"].iloc[0]
    assert abs(b["closure_ground_rel"]) < 5e-3 and abs(b["closure_inertial_rel"]) < 5e-3
    assert b["dv_initial_ground_ms"] == pytest.approx(170.0, rel=1e-6) and b["thesis_ideal_ms"] == 11289
    assert (tmp_path / "report" / "altitude_velocity.png").stat().st_size > 10_000


@pytest.mark.parametrize("args, message", [
    (["--sobol", "-1"], "--sobol must be >= 0, got -1"),
    (["--accuracy", "2"], "--accuracy must be in (0, 1), got 2.0"),
    (["--accuracy", "nan"], "--accuracy must be in (0, 1), got nan"),
    (["--seed", "-3"], "--seed must be >= 0, got -3"),
])
def test_refine_refuses_bad_settings_with_one_line(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exit_info:
        refine_command.main([str(tmp_path)] + args)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_refine_refuses_a_folder_without_runs(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        refine_command.main([str(tmp_path / "none")])
    assert exit_info.value.code == 2 and "no such directory" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        refine_command.main([str(tmp_path)])
    assert "holds no run" in capsys.readouterr().err
