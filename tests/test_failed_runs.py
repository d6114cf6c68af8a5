"""Failed ascents never look good, as a user meets them (issue 16): through evaluate, the problem and the CSVs."""

import builtins
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from nasp_drake.gnc.decision import nominal_decision
from nasp_drake.campaign.problem import AscentProblem
from nasp_drake.simulation.scenario import AscentScenario
from nasp_drake.simulation.evaluate import evaluate, evaluate_batch
from synthetic import synthetic_vehicle, write_synthetic_table_dir


@pytest.fixture(scope="module")
def vehicle():
    return synthetic_vehicle()


def test_a_run_that_ends_on_the_time_limit_is_failed_and_has_no_payload(vehicle):
    scenario = AscentScenario(duration_s=20.0)  # 20 s of flight cannot reach 120 km
    result = evaluate(nominal_decision(), scenario, vehicle)
    assert result.termination_reason == "time_limit"
    assert result.failed and result.failure_reason == "target_altitude_not_reached"
    assert (result.f1, result.f2, result.payload_kg) == (1.0, 1.0, 0.0)
    assert result.summary()["failure_reason"] == "target_altitude_not_reached"
    thesis = evaluate(nominal_decision(), AscentScenario(duration_s=20.0, failure_rule="thesis"), vehicle)
    assert not thesis.failed and 0.0 < thesis.f1 < 1.0  # eq 5.14 as printed evaluates it as it is


def test_a_run_that_breaks_a_table_8_6_limit_is_failed(vehicle):
    import dataclasses

    from nasp_drake.simulation import evaluate as E
    from nasp_drake.outcome.termination import REASONS
    base = AscentScenario(duration_s=20.0, failure_rule="thesis")
    flown = evaluate(nominal_decision(), base, vehicle)
    code = {v: k for k, v in REASONS.items()}[flown.termination_reason]
    maxima = (flown.max_dynamic_pressure_pa, flown.max_heat_flux_wm2, flown.max_axial_acceleration_g0)

    def judged(limit_factor, rule):
        # the same flight judged against a dynamic-pressure limit of (its maximum / limit_factor)
        settings = dataclasses.replace(base.settings, dynamic_pressure_limit=maxima[0] / limit_factor)
        scenario = dataclasses.replace(base, settings=settings, failure_rule=rule)
        return E._result(nominal_decision(), scenario, code, round(flown.time_s / base.dt_s), flown.final_state, maxima)

    assert not judged(1.5, "thesis").failed
    broken = judged(2.0, "thesis")
    assert broken.failed and broken.failure_reason == "dynamic_pressure_limit" and broken.payload_kg == 0.0
    assert judged(1.03, "strict").failure_reason == "dynamic_pressure_limit"  # the limit is named before the altitude
    assert judged(1.01, "strict").failure_reason == "target_altitude_not_reached"  # within the 2 % tolerance


def test_the_batch_and_the_problem_penalise_the_same_runs(vehicle, tmp_path):
    scenario = AscentScenario(duration_s=20.0)
    problem = AscentProblem(scenario, table_dir=write_synthetic_table_dir(tmp_path))
    x = np.array([nominal_decision().vector(), nominal_decision().vector()])
    f = problem.batch_fitness(x.ravel()).reshape(-1, 2)
    assert (f == 1.0).all()
    (r, _) = evaluate_batch(x, scenario, vehicle)
    assert r.failed and r.failure_reason == "target_altitude_not_reached"


def test_the_digitize_report_says_which_extra_it_needs(monkeypatch):
    path = Path(__file__).resolve().parent.parent / "tables" / "digitize" / "report.py"
    spec = importlib.util.spec_from_file_location("digitize_report", path)
    report = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(report)
    real = builtins.__import__

    def without_tabulate(name, *a, **k):
        if name == "tabulate":
            raise ImportError("No module named 'tabulate'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", without_tabulate)
    with pytest.raises(SystemExit) as exc:
        report._require_tabulate()
    assert "tabulate" in str(exc.value.code) and '".[digitize]"' in str(exc.value.code)


@pytest.mark.slow
def test_the_lateral_mock_run_on_the_tm_data_reaches_orbit_or_is_an_error():
    """The t0 = 0 mock run (thesis 8.3.1) on the digitized tables: the Table 8.13 centre fails (known pitch
    divergence, see test_acceptance), which is an error naming the way out; the example vector reaches orbit."""
    from nasp_drake.campaign import optimizer as O
    from nasp_drake.model.vehicle.tables import DEFAULT_TABLE_DIR
    example = Path(__file__).resolve().parents[1] / "examples" / "decision_t0_0_reaches_orbit.json"
    try:
        raan = O.target_raan_from_mock_run(AscentScenario(), DEFAULT_TABLE_DIR)
    except O.OptimizeError as exc:
        assert "--target-raan-deg" in str(exc) and "--mock-decision-vector" in str(exc)
    else:
        assert 0.0 <= raan < 2 * np.pi
    from nasp_drake.simulation.runner import scenario_with_masses
    # the example reaches orbit laterally with chapter 8's masses (the campaign's default)
    raan = O.target_raan_from_mock_run(scenario_with_masses("thesis-ch8"), DEFAULT_TABLE_DIR, example)
    assert 0.0 <= raan < 2 * np.pi
