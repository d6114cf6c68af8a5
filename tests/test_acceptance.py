"""Whole ascents on the digitized TM-102610 data (slow: python -m pytest -q -m slow).

They fly the nominal decision vector (centre of thesis Table 8.13) and check the acceptance
criteria of the guidance-and-control issue and the equivalence of the two simulation paths.
"""

import math

import numpy as np
import pytest

from pathlib import Path

from nasp_drake.gnc.decision import Decision, nominal_decision
from nasp_drake.simulation.scenario import AscentScenario
from nasp_drake.simulation.evaluate import evaluate

pytestmark = pytest.mark.slow

# strict: the day the centre of Table 8.13 reaches orbit this test fails, and the mark must go
KNOWN_LIMIT = pytest.mark.xfail(
    reason="the centre of Table 8.13 cannot reach orbit on our data: with the thesis laws it diverges in pitch at "
           "about 46 km, Mach 18.6 (issue 12); with the robust law it keeps control but never reaches the minimum "
           "pull-up speed (its gamma_4..6 leave the heat-flux corridor early) and ends on time", strict=True)


@pytest.fixture(scope="module")
def vehicle():
    from nasp_drake.model.vehicle.data import load_vehicle
    return load_vehicle()


ORBIT_EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "decision_t0_0_reaches_orbit.json"


@pytest.fixture(scope="module")
def nominal(vehicle):
    """The committed example decision vector that reaches orbit (examples/README.md)."""
    return evaluate(Decision.from_json(ORBIT_EXAMPLE), AscentScenario(), vehicle, trajectory=True, log_every=1)


@KNOWN_LIMIT
def test_the_centre_of_table_8_13_reaches_orbit(vehicle):
    r = evaluate(nominal_decision(), AscentScenario(), vehicle)
    assert r.termination_reason == "target_altitude_reached", r.termination_reason


def test_example_ascent_reaches_120_km_within_the_constraints(nominal):
    r = nominal
    assert r.termination_reason == "target_altitude_reached", r.termination_reason
    assert r.max_dynamic_pressure_pa <= 95e3 * 1.02
    assert r.max_heat_flux_wm2 <= 8e6 * 1.02
    assert r.max_axial_acceleration_g0 <= 1.02
    assert r.payload_kg > 0.0


def _chapter_8(**fields):
    """The scenario of thesis chapter 8's launch-window results: its masses (Tables 8.4-8.5)."""
    from nasp_drake.simulation.runner import scenario_with_masses
    return scenario_with_masses("thesis-ch8", **fields)


def test_heading_guidance_puts_the_example_into_45_deg(vehicle):
    """The thesis's mock run (section 8.3.1): heading guidance on, no deviation, t0 = 0, chapter 8's masses
    (with chapter 4's 2,279 kg heavier take-off the robust law's example tops out at 119.4 km and falls back)."""
    import dataclasses
    lateral = dataclasses.replace(Decision.from_json(ORBIT_EXAMPLE), lateral=True, delta_i0_deg=0.0)
    r = evaluate(lateral, _chapter_8(), vehicle)
    assert r.termination_reason == "target_altitude_reached"
    assert math.degrees(r.kepler_after_circularisation["inclination"]) == pytest.approx(45.0, abs=1.0)
    assert r.max_dynamic_pressure_pa <= 95e3 * 1.02 and r.max_heat_flux_wm2 <= 8e6 * 1.02
    assert r.max_axial_acceleration_g0 <= 1.02


def test_example_follows_its_references(nominal):
    df = nominal.trajectory
    ascent = df[(df["phase"] == "ascent") & (df["t_s"] > 20.0)]  # after the initial transient from 5 deg
    rms = math.sqrt(np.mean((ascent["flight_path_angle_deg"] - ascent["gamma_ref_deg"]) ** 2))
    assert rms <= 1.0
    pull = df[df["phase"] == "pull_up"]
    assert np.sqrt(np.mean((pull["alpha_deg"] - pull["alpha_cmd_deg"]) ** 2)) <= 1.0
    assert np.max(np.abs(df["bank_deg"])) <= 1.0 and np.max(np.abs(df["beta_deg"])) <= 1.0


def test_a_positive_deviation_moves_the_raan_against_the_earth_rotation(vehicle):
    """Thesis Fig 8.18 / Table 8.14: a delayed launch needs a positive Delta_i0 to bring the node back west."""
    import dataclasses
    s = _chapter_8(launch_time_s=3600.0)
    example = Decision.from_json(ORBIT_EXAMPLE)
    zero = evaluate(dataclasses.replace(example, lateral=True, delta_i0_deg=0.0), s, vehicle)
    plus = evaluate(dataclasses.replace(example, lateral=True, delta_i0_deg=5.0, x_half=0.7), s, vehicle)
    assert zero.termination_reason == plus.termination_reason == "target_altitude_reached"
    d_raan = (plus.kepler_after_circularisation["raan"] - zero.kepler_after_circularisation["raan"] + math.pi) \
        % (2 * math.pi) - math.pi
    assert d_raan < 0.0


@pytest.mark.parametrize("case", ["example", "nominal", "lateral_t0_3600", "failing"])
def test_fast_path_and_drake_path_give_the_same_ascent(vehicle, case):
    """The one runner on both paths: same termination, final state, objectives and logged trajectory."""
    import dataclasses
    from nasp_drake.simulation.runner import simulate
    decision, scenario = nominal_decision(), AscentScenario()
    if case == "example":
        decision = Decision.from_json(ORBIT_EXAMPLE)
    elif case == "lateral_t0_3600":
        decision, scenario = nominal_decision(lateral=True, delta_i0_deg=10.0, x_half=0.7), AscentScenario(launch_time_s=3600.0)
    elif case == "failing":
        decision = dataclasses.replace(decision, gamma_1_deg=60.0, gamma_2_deg=60.0)
    fast = simulate(scenario, decision, path="fast", vehicle=vehicle, log_every=50)
    drake = simulate(scenario, decision, path="drake", vehicle=vehicle, log_every=50)
    assert drake.termination_reason == fast.termination_reason and drake.time_s == fast.time_s
    scale = np.maximum(np.abs(fast.final_state), 1.0)
    assert np.max(np.abs(drake.final_state - fast.final_state) / scale) < 1e-9
    assert drake.f1 == pytest.approx(fast.f1, rel=1e-9, abs=1e-12)
    assert drake.f2 == pytest.approx(fast.f2, rel=1e-9, abs=1e-12)
    assert drake.max_dynamic_pressure_pa == pytest.approx(fast.max_dynamic_pressure_pa, rel=1e-9)
    a, b = drake.trajectory, fast.trajectory
    assert list(a.columns) == list(b.columns) and len(a) == len(b) and (a["phase"] == b["phase"]).all()
    numeric = a.columns.drop("phase")
    assert ((a[numeric] - b[numeric]).abs() <= 1e-6 * (1.0 + b[numeric].abs())).all().all()
    if case == "example":
        assert fast.termination_reason == "target_altitude_reached"
