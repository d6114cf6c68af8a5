"""Objectives of the ascent optimisation: circularisation (eqs 5.22-5.23), f1, f2, payload, penalty."""

import math

import numpy as np
import pytest

from nasp_drake.model import orbit as O
from nasp_drake.model.environment.earth import G0, MU_EARTH, R_EARTH_MEAN
from nasp_drake.outcome import insertion as N
from nasp_drake.outcome import objectives as J
from nasp_drake.outcome import termination as T

DEG = math.pi / 180.0
R120 = R_EARTH_MEAN + 120.0e3
V120 = O.circular_speed(R120)
ISP_G0 = 465.0 * G0


def _state(speed, flight_path_angle=0.0, inclination=45.0 * DEG, radius=R120):
    """Inertial state on the x-axis, horizontal direction in the plane of ``inclination``."""
    r = np.array([radius, 0.0, 0.0])
    horizontal = np.array([0.0, math.cos(inclination), math.sin(inclination)])
    radial = np.array([1.0, 0.0, 0.0])
    v = speed * (math.cos(flight_path_angle) * horizontal + math.sin(flight_path_angle) * radial)
    return r, v


# ---------------------------------------------------------------- circularisation


def test_already_circular_needs_no_burn_and_keeps_its_mass():
    r, v = _state(V120)
    burn = J.circularise(r, v, 80000.0)
    assert abs(burn.delta_v_required) < 1e-9 and abs(burn.delta_v) < 1e-9
    assert burn.mass_final == pytest.approx(80000.0, rel=1e-15) and burn.propellant_mass < 1e-9
    assert not burn.propellant_limited
    assert burn.elements.eccentricity < 1e-9
    assert burn.elements.inclination == pytest.approx(45.0 * DEG, abs=1e-12)


def test_rocket_equation_by_hand():
    r, v = _state(V120 - 300.0)
    burn = J.circularise(r, v, 70000.0)
    assert burn.delta_v_required == pytest.approx(300.0, abs=1e-9)
    assert burn.delta_v == pytest.approx(300.0, abs=1e-9)
    # 70000 / exp(300 / (465 * 9.80665)) = 70000 / exp(0.0657881) = 70000 / 1.068001 = 65543.0 kg
    assert burn.mass_final == pytest.approx(70000.0 / math.exp(300.0 / 4560.09225), rel=1e-12)
    assert burn.mass_final == pytest.approx(65543.0, abs=0.1)
    assert burn.propellant_mass == pytest.approx(70000.0 - burn.mass_final)
    assert np.linalg.norm(burn.velocity_I) == pytest.approx(V120, rel=1e-14)
    assert burn.elements.eccentricity < 1e-9
    assert burn.elements.semi_major_axis == pytest.approx(R120, rel=1e-9)


def test_insufficient_propellant_gives_the_eq_5_23_maximum_and_the_empty_mass():
    r, v = _state(V120 - 300.0)
    burn = J.circularise(r, v, 60500.0, empty_mass=59968.0)
    expected = ISP_G0 * math.log(60500.0 / 59968.0)  # about 40.3 m/s
    assert expected == pytest.approx(40.3, abs=0.05)
    assert burn.propellant_limited
    assert burn.delta_v == pytest.approx(expected, rel=1e-12)
    assert burn.mass_final == 59968.0
    assert np.linalg.norm(burn.velocity_I) == pytest.approx(V120 - 300.0 + expected, rel=1e-14)
    empty = J.circularise(r, v, 59000.0, empty_mass=59968.0)  # already below the empty mass
    assert empty.delta_v == 0.0 and empty.mass_final == 59000.0 and empty.propellant_limited


def test_burn_along_the_velocity_keeps_the_flight_path_angle():
    gamma = 3.0 * DEG
    r, v = _state(V120 - 150.0, flight_path_angle=gamma)
    burn = J.circularise(r, v, 80000.0)
    v_after = burn.velocity_I
    np.testing.assert_allclose(v_after / np.linalg.norm(v_after), v / np.linalg.norm(v), atol=1e-15)
    # circular speed at r with flight-path angle gamma: a = r, e = |sin gamma|
    assert burn.elements.semi_major_axis == pytest.approx(R120, rel=1e-9)
    assert burn.elements.eccentricity == pytest.approx(math.sin(gamma), rel=1e-9)
    assert burn.elements.inclination == pytest.approx(45.0 * DEG, abs=1e-12)


def test_overspeed_brakes_and_pays_for_it():
    r, v = _state(V120 + 100.0)
    burn = J.circularise(r, v, 80000.0)
    assert burn.delta_v == pytest.approx(-100.0, abs=1e-9)
    assert burn.mass_final == pytest.approx(80000.0 * math.exp(-100.0 / ISP_G0), rel=1e-12)
    assert np.linalg.norm(burn.velocity_I) == pytest.approx(V120, rel=1e-14)


def test_helpers_of_eqs_5_22_5_23():
    assert N.mass_after_burn(1000.0, ISP_G0, 465.0, G0) == pytest.approx(1000.0 / math.e)
    assert N.mass_after_burn(1000.0, -ISP_G0, 465.0, G0) == pytest.approx(1000.0 / math.e)  # braking costs too
    assert N.maximum_delta_v(1000.0 * math.e, 1000.0, 465.0, G0) == pytest.approx(ISP_G0)
    assert N.maximum_delta_v(900.0, 1000.0, 465.0, G0) == 0.0


# ---------------------------------------------------------------- f1, payload


def test_fuel_objective_limits_and_masses():
    # defaults: the chapter-8 masses (Tables 8.4, 5.11; explicit arguments: one compiled signature for the file)
    assert (J.TAKE_OFF_MASS, J.EMPTY_MASS) == (133800.0, 58968.0)
    full = (J.TAKE_OFF_MASS, J.EMPTY_MASS)
    assert J.fuel_objective(133800.0, *full) == 0.0
    assert J.fuel_objective(58968.0, *full) == 1.0
    assert J.fuel_objective(0.5 * (133800.0 + 58968.0), *full) == pytest.approx(0.5)
    # the thesis's alternative masses (section 4.2) as arguments
    assert J.fuel_objective(136079.0, 136079.0, 59968.0) == 0.0
    assert J.fuel_objective(59968.0, 136079.0, 59968.0) == 1.0


def test_payload_eq_8_2_is_the_propellant_left():
    full = (J.TAKE_OFF_MASS, J.EMPTY_MASS)
    assert J.payload_mass(0.0, *full) == pytest.approx(133800.0 - 58968.0)
    assert J.payload_mass(1.0, *full) == 0.0
    m_final = 64074.0  # 5106 kg payload, the nominal launch of Table 8.15
    assert J.payload_mass(J.fuel_objective(m_final, *full), *full) == pytest.approx(5106.0, abs=1e-9)


# ---------------------------------------------------------------- f2


def test_target_orbit_objective_is_zero_at_the_target():
    assert J.target_orbit_objective_longitudinal(120e3, J.TARGET_SPEED, 0.0, 120e3, J.TARGET_SPEED, 0.0, 170.0) == 0.0
    assert J.target_orbit_objective_lateral(
        120e3, J.TARGET_SPEED, 0.0, 45.0 * DEG, 306.0 * DEG, 120e3, J.TARGET_SPEED, 45.0 * DEG, 306.0 * DEG, 0.0, 170.0
    ) == 0.0
    assert J.TARGET_SPEED == pytest.approx(7836.3, abs=0.05)


def test_target_orbit_objective_by_hand():
    # half the altitude, target speed, e = 0.1: sqrt((0.25 + 0 + 0.01) / 3)
    f2 = J.target_orbit_objective_longitudinal(60e3, 7836.3, 0.1, 120e3, 7836.3, 0.0, 170.0)
    assert f2 == pytest.approx(math.sqrt(0.26 / 3.0))
    # lateral: i = 40.5 deg -> f_i = 0.1; RAAN 297 deg -> f_Omega = 0.05
    f2 = J.target_orbit_objective_lateral(
        120e3, 7836.3, 0.0, 40.5 * DEG, 297.0 * DEG, 120e3, 7836.3, 45.0 * DEG, 306.0 * DEG, 0.0, 170.0
    )
    assert f2 == pytest.approx(math.sqrt((0.01 + 0.0025) / 5.0))
    assert J.normalised_shortfall(7836.3, 170.0, 170.0) == 1.0


def test_raan_wrap_both_branches_of_eq_5_35():
    target = 306.0 * DEG
    # first branch: Omega >= Omega_t - pi (126 deg)
    assert J.raan_objective(target, 300.0 * DEG) == pytest.approx(6.0 / 180.0)
    assert J.raan_objective(target, 350.0 * DEG) == pytest.approx(-44.0 / 180.0)
    assert J.raan_objective(target, 126.0 * DEG) == pytest.approx(1.0)
    # second branch: Omega < Omega_t - pi, 0 deg is 54 deg past the target
    assert J.raan_objective(target, 0.0) == pytest.approx(-54.0 / 180.0)
    assert J.raan_objective(target, 10.0 * DEG) == pytest.approx(-64.0 / 180.0)
    assert J.raan_objective(target, 125.0 * DEG) == pytest.approx(-179.0 / 180.0)
    # mirror branch for a target below 180 deg
    assert J.raan_objective(20.0 * DEG, 350.0 * DEG) == pytest.approx(30.0 / 180.0)


# ---------------------------------------------------------------- penalty and the whole evaluation


def test_penalty_eq_5_14():
    assert J.penalised_objectives(0.3, 0.01, True) == (1.0, 1.0)
    assert J.penalised_objectives(0.3, 0.01, False) == (0.3, 0.01)
    for code in (T.ALTITUDE_BELOW_MINIMUM, T.ALPHA_BELOW_MINIMUM, T.ALPHA_ABOVE_MAXIMUM, T.NON_FINITE_STATE):
        assert J.is_failed_run(code)
    for code in (T.TARGET_ALTITUDE_REACHED, T.MASS_BELOW_EMPTY, T.TIME_LIMIT, T.RUNNING):
        assert not J.is_failed_run(code)


def test_ascent_objectives_at_the_target_orbit():
    r, v = O.kepler_to_cartesian_kernel(R120, 0.0, 45.0 * DEG, 306.0 * DEG, 0.0, 0.4, MU_EARTH)
    result = J.ascent_objectives(r, v, 70000.0, T.TARGET_ALTITUDE_REACHED)
    assert result.circularisation is not None and abs(result.circularisation.delta_v) < 1e-6
    assert result.f2 == pytest.approx(0.0, abs=1e-9)
    assert result.f1 == pytest.approx((133800.0 - 70000.0) / (133800.0 - 58968.0), rel=1e-12)
    assert result.payload_mass == pytest.approx(70000.0 - 58968.0, rel=1e-9)
    assert not result.failed
    longitudinal = J.ascent_objectives(r, v, 70000.0, T.TARGET_ALTITUDE_REACHED, lateral=False)
    assert longitudinal.f2 == pytest.approx(0.0, abs=1e-9)


def test_ascent_objectives_circularise_only_at_the_target_altitude_and_penalise_failures():
    r, v = _state(V120 - 300.0)
    reached = J.ascent_objectives(r, v, 70000.0, T.TARGET_ALTITUDE_REACHED, lateral=False)
    assert reached.mass_final == pytest.approx(70000.0 / math.exp(300.0 / ISP_G0), rel=1e-12)
    assert reached.speed == pytest.approx(V120, rel=1e-12)
    timed_out = J.ascent_objectives(r, v, 70000.0, T.TIME_LIMIT, lateral=False, rule="thesis")
    assert timed_out.circularisation is None and timed_out.mass_final == 70000.0
    assert timed_out.f2 > reached.f2 and not timed_out.failed  # the thesis evaluates it as it is
    crashed = J.ascent_objectives(r, v, 70000.0, T.ALTITUDE_BELOW_MINIMUM)
    assert crashed.failed and (crashed.f1, crashed.f2) == (1.0, 1.0) and crashed.payload_mass == 0.0


# ---------------------------------------------------------------- failure rules (issue 16)

MAXIMA_OK = (94.0e3, 7.9e6, 0.99)  # under every Table 8.6 limit


def test_a_time_limit_run_is_failed_by_default_and_earns_no_payload():
    r, v = _state(7000.0, radius=R_EARTH_MEAN + 60.0e3)  # stuck at 60 km with propellant left
    obj = J.ascent_objectives(r, v, 90000.0, T.TIME_LIMIT, lateral=False, maxima=MAXIMA_OK)
    assert obj.failed and obj.failure_reason == "target_altitude_not_reached"
    assert (obj.f1, obj.f2, obj.payload_mass) == (1.0, 1.0, 0.0)
    thesis = J.ascent_objectives(r, v, 90000.0, T.TIME_LIMIT, lateral=False, maxima=MAXIMA_OK, rule="thesis")
    assert not thesis.failed and thesis.f1 < 1.0 and thesis.payload_mass > 0.0


@pytest.mark.parametrize("index,reason", [(0, "dynamic_pressure_limit"), (1, "heat_flux_limit"),
                                          (2, "axial_load_limit")])
def test_a_run_that_breaks_a_table_8_6_limit_is_failed(index, reason):
    r, v = _state(V120 - 300.0)
    limits = (95.0e3, 8.0e6, 1.0)
    for factor, strict_fails, thesis_fails in ((1.019, False, False), (1.03, True, False), (2.0, True, True)):
        maxima = list(MAXIMA_OK)
        maxima[index] = factor * limits[index]
        strict = J.ascent_objectives(r, v, 70000.0, T.TARGET_ALTITUDE_REACHED, lateral=False, maxima=maxima)
        thesis = J.ascent_objectives(r, v, 70000.0, T.TARGET_ALTITUDE_REACHED, lateral=False, maxima=maxima,
                                     rule="thesis")
        assert strict.failed == strict_fails and thesis.failed == thesis_fails, factor
        if strict_fails:
            assert strict.failure_reason == reason and strict.payload_mass == 0.0 and strict.f1 == 1.0
        else:
            assert strict.failure_reason == "" and 0.0 < strict.f1 < 1.0 and strict.payload_mass > 0.0


def test_payload_is_never_negative_and_zero_exactly_when_failed():
    r, v = _state(V120 - 300.0)
    empty = J.ascent_objectives(r, v, 59000.0, T.MASS_BELOW_EMPTY, lateral=False, maxima=MAXIMA_OK, rule="thesis")
    assert empty.failed and empty.failure_reason == "propellant_exhausted" and empty.payload_mass == 0.0
    # reaches 120 km but the circularisation burns down to the empty mass: no payload, so failed, and
    # it cannot be mistaken for a success with f1 = 1
    starved = J.ascent_objectives(r, v, 60000.0, T.TARGET_ALTITUDE_REACHED, lateral=False, maxima=MAXIMA_OK)
    assert starved.circularisation.propellant_limited and starved.failed
    assert starved.failure_reason == "propellant_exhausted"
    rng = np.random.default_rng(4)
    for _ in range(200):
        code = int(rng.choice([T.TARGET_ALTITUDE_REACHED, T.TIME_LIMIT, T.MASS_BELOW_EMPTY, T.ALPHA_ABOVE_MAXIMUM]))
        mass = float(rng.uniform(58000.0, 136000.0))
        rr, vv = _state(float(rng.uniform(6000.0, 8200.0)), radius=R_EARTH_MEAN + float(rng.uniform(30e3, 121e3)))
        maxima = rng.uniform(0.5, 1.2, 3) * np.array([95e3, 8e6, 1.0])
        for rule in J.FAILURE_RULES:
            o = J.ascent_objectives(rr, vv, mass, code, lateral=False, maxima=maxima, rule=rule)
            assert o.payload_mass >= 0.0
            assert (o.payload_mass == 0.0) == o.failed == (o.f1 == 1.0) == bool(o.failure_reason)


def test_unknown_failure_rule_is_refused():
    r, v = _state(V120)
    with pytest.raises(ValueError, match="failure rule must be one of strict, thesis"):
        J.ascent_objectives(r, v, 70000.0, T.TARGET_ALTITUDE_REACHED, rule="lenient")
