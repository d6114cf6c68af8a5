"""Fast-path evaluation API: single and batch runs agree, perturbations wrap the scenario."""

import dataclasses
import math

import numpy as np
import pytest

from nasp_drake.gnc.decision import nominal_decision
from nasp_drake.simulation.scenario import AscentScenario
from nasp_drake.simulation.evaluate import evaluate, evaluate_batch
from synthetic import synthetic_vehicle

VEHICLE = synthetic_vehicle()
# 15 s of flight never reaches 120 km: the thesis failure rule keeps its objectives unpenalised, to compare
SCENARIO = AscentScenario(duration_s=15.0, failure_rule="thesis")


def test_batch_equals_one_by_one_and_does_not_depend_on_threads():
    from numba import set_num_threads, config
    decisions = [nominal_decision(), dataclasses.replace(nominal_decision(), gamma_1_deg=16.0),
                 nominal_decision(lateral=True, delta_i0_deg=5.0)]
    single = [evaluate(d, SCENARIO, VEHICLE) for d in decisions]
    batch = evaluate_batch(decisions, SCENARIO, VEHICLE)
    set_num_threads(1)
    try:
        batch_one_thread = evaluate_batch(decisions, SCENARIO, VEHICLE)
    finally:
        set_num_threads(config.NUMBA_NUM_THREADS)
    for a, b, c in zip(single, batch, batch_one_thread):
        assert np.array_equal(a.final_state, b.final_state) and np.array_equal(b.final_state, c.final_state)
        assert a.f1 == b.f1 == c.f1 and a.termination_reason == b.termination_reason
    assert single[0].f1 != single[1].f1  # the decision vector matters


def test_zero_perturbation_reproduces_the_unperturbed_run_and_a_bias_changes_it():
    base = evaluate(nominal_decision(), SCENARIO, VEHICLE)
    zero = evaluate(nominal_decision(), dataclasses.replace(SCENARIO, heading_offset_rad=0.0, speed_scale=1.0,
                                                             actuator_bias=(0.0,) * 9), VEHICLE)
    assert np.array_equal(base.final_state, zero.final_state)
    bias = [0.0] * 9
    bias[0] = bias[1] = math.radians(2.0)
    biased = evaluate(nominal_decision(), dataclasses.replace(SCENARIO, actuator_bias=tuple(bias)), VEHICLE)
    assert not np.array_equal(base.final_state, biased.final_state)


def test_trajectory_has_the_simulate_columns_and_reference_values():
    r = evaluate(nominal_decision(), dataclasses.replace(SCENARIO, failure_rule="strict"), VEHICLE, trajectory=True,
                 log_every=10)
    for col in ("t_s", "altitude_m", "alpha_deg", "gamma_ref_deg", "alpha_cmd_deg", "bank_cmd_deg", "raan_deg"):
        assert col in r.trajectory.columns
    assert r.trajectory["t_s"].iloc[-1] == pytest.approx(15.0)
    assert r.termination_reason == "time_limit"
    # by default a run that does not reach 120 km is failed (issue 16); the thesis rule evaluates it as it is
    assert r.failed is True and r.failure_reason == "target_altitude_not_reached" and r.f1 == 1.0
    thesis = evaluate(nominal_decision(), SCENARIO, VEHICLE)
    assert thesis.failed is False and 0.0 < thesis.f1 < 1.0 and thesis.payload_kg > 0.0


def test_falling_back_above_60_km_ends_the_ascent_on_energy():
    """Termination kernel on hand-made states: descending above the fall-back altitude is an apogee below the
    target (not in Table 5.11: such a run would otherwise end on an alpha limit on its way down)."""
    import numpy as np

    from nasp_drake.outcome import termination as T
    from nasp_drake.simulation.scenario import AscentScenario

    limits = AscentScenario().limits()
    x = np.zeros(14)
    x[0], x[13] = 6371e3 + 110e3, 1e5
    x[3], x[4] = -10.0, 7800.0  # r . v < 0: falling back
    assert T.termination_code(100.0, x, 110e3, 0.0, limits) == T.APOGEE_BELOW_TARGET
    assert T.REASONS[T.APOGEE_BELOW_TARGET] == "apogee_below_target"
    x[3] = 10.0  # still climbing
    assert T.termination_code(100.0, x, 110e3, 0.0, limits) == T.RUNNING
    x[3] = -10.0  # descending below 60 km (before the pull-up) is left to the guidance
    assert T.termination_code(100.0, x, 40e3, 0.0, limits) == T.RUNNING
    # off unless asked for: the orbit and plant checks coast through their perigee and apogee
    assert T.termination_code(100.0, x, 110e3, 0.0, T.termination_limits()) == T.RUNNING


def test_many_scenarios_in_one_batch_equal_each_alone():
    """The public batch API: launch times, masses, durations, biases and control laws differ per ascent; every
    result is, to the bit, the one its scenario gives alone."""
    from nasp_drake.gnc.settings import GncSettings
    from nasp_drake.simulation.evaluate import evaluate_many

    bias = [0.0] * 9
    bias[0] = math.radians(0.5)
    cases = [(nominal_decision(), dataclasses.replace(SCENARIO, launch_time_s=-3600.0)),
             (nominal_decision(lateral=True, delta_i0_deg=5.0), dataclasses.replace(
                 SCENARIO, launch_time_s=1800.0, take_off_mass_kg=133800.0, empty_mass_kg=58968.0, duration_s=9.0)),
             (nominal_decision(), dataclasses.replace(SCENARIO, actuator_bias=tuple(bias),
                                                      settings=GncSettings(control_law="thesis")))]
    many = evaluate_many(cases, VEHICLE)
    for (decision, scenario), result in zip(cases, many):
        alone = evaluate(decision, scenario, VEHICLE)
        assert result.final_state.tobytes() == alone.final_state.tobytes()
        assert (result.f1, result.f2, result.time_s) == (alone.f1, alone.f2, alone.time_s)
    assert many[1].time_s == pytest.approx(9.0)
    with pytest.raises(TypeError, match="case 0: expected a \\(Decision, AscentScenario\\) pair"):
        evaluate_many([(SCENARIO, nominal_decision())], VEHICLE)
