"""Orbit insertion and accuracy kernels (nasp_drake.outcome.insertion) on hand-worked cases."""

import math

import numpy as np
import pytest

from nasp_drake.model import orbit as O
from nasp_drake.model.environment.earth import G0, MU_EARTH, R_EARTH_MEAN
from nasp_drake.outcome import insertion as N
from nasp_drake.outcome import objectives as J

DEG = math.pi / 180.0
R120 = R_EARTH_MEAN + 120.0e3
V120 = math.sqrt(MU_EARTH / R120)  # 7836.34 m/s (eq 5.21)
ISP = 465.0
EMPTY = 59968.0


def _basis(inclination, raan, arg_latitude):
    """Radial and horizontal-prograde unit vectors on the circular orbit (i, Omega) at argument of latitude u."""
    c_o, s_o, c_i, s_i = math.cos(raan), math.sin(raan), math.cos(inclination), math.sin(inclination)
    node = np.array([c_o, s_o, 0.0])
    ahead = np.array([-s_o * c_i, c_o * c_i, s_i])
    radial = math.cos(arg_latitude) * node + math.sin(arg_latitude) * ahead
    horizontal = -math.sin(arg_latitude) * node + math.cos(arg_latitude) * ahead
    return radial, horizontal


def _state(horizontal_speed, radial_speed=0.0, inclination=45.0 * DEG, raan=306.0 * DEG, arg_latitude=0.7,
           radius=R120):
    radial, horizontal = _basis(inclination, raan, arg_latitude)
    return radius * radial, horizontal_speed * horizontal + radial_speed * radial


def _climbing(gamma, speed=V120, **kw):
    return _state(speed * math.cos(gamma), speed * math.sin(gamma), **kw)


def _insert(r, v, mass=80000.0, empty=EMPTY, isp=ISP):
    v_out, kep = np.empty(3), np.empty(O.KEP_SIZE)
    required, applied, mass_after = N.true_insertion_kernel(r, v, mass, empty, isp, MU_EARTH, G0, v_out, kep)
    return required, applied, mass_after, v_out, kep


def _thesis_burn(r, v, mass=80000.0):
    v_out, kep = np.empty(3), np.empty(O.KEP_SIZE)
    N.circularisation_kernel(r, v, mass, EMPTY, ISP, MU_EARTH, G0, v_out, kep)
    return v_out, kep


def _altitudes(kep):
    return N.apsis_altitudes(kep[O.KEP_SEMI_MAJOR_AXIS], kep[O.KEP_ECCENTRICITY], MU_EARTH)


# ---------------------------------------------------------------- true insertion


def test_a_circular_state_needs_no_burn_and_stays_circular():
    r, v = _state(V120)
    required, applied, mass_after, v_out, kep = _insert(r, v)
    assert required < 1e-8 and applied == required
    assert mass_after == pytest.approx(80000.0, rel=1e-14)
    np.testing.assert_allclose(v_out, v, rtol=0, atol=1e-8)
    assert kep[O.KEP_ECCENTRICITY] < 1e-12


@pytest.mark.parametrize("gamma_deg", [0.5, 1.0504667623591804, 3.0, 10.0, -2.0])
def test_circular_speed_at_a_flight_path_angle_needs_2v_sin_half_gamma_and_ends_circular_at_120_km(gamma_deg):
    gamma = gamma_deg * DEG
    r, v = _climbing(gamma)
    required, applied, _, v_out, kep = _insert(r, v, mass=130000.0)  # 10 deg: 1366 m/s, within the propellant
    assert required == pytest.approx(2.0 * V120 * math.sin(0.5 * abs(gamma)), rel=1e-12)
    assert applied == required
    assert np.linalg.norm(v_out) == pytest.approx(V120, rel=1e-14)
    assert abs(np.dot(v_out, r)) < 1e-9 * R120 * V120  # horizontal
    assert kep[O.KEP_ECCENTRICITY] < 1e-12
    perigee, apogee = _altitudes(kep)
    assert perigee == pytest.approx(120.0e3, abs=1e-3) and apogee == pytest.approx(120.0e3, abs=1e-3)
    # the burn stays in the plane of r and v: inclination and node unchanged
    assert kep[O.KEP_INCLINATION] == pytest.approx(45.0 * DEG, abs=1e-12)
    assert kep[O.KEP_RAAN] == pytest.approx(306.0 * DEG, abs=1e-12)


def test_the_thesis_burn_along_the_velocity_keeps_e_sin_gamma_the_true_insertion_does_not():
    """At 120 km with circular speed, gamma = 1.05 deg: eqs 5.22-5.23 leave a 1 km perigee, the true insertion 120 km."""
    gamma = math.asin(1.0 - (R_EARTH_MEAN + 1.0e3) / R120)  # perigee r (1 - sin gamma) = R + 1 km
    r, v = _climbing(gamma)
    _, thesis = _thesis_burn(r, v)
    assert thesis[O.KEP_ECCENTRICITY] == pytest.approx(math.sin(gamma), rel=1e-9)
    assert thesis[O.KEP_SEMI_MAJOR_AXIS] == pytest.approx(R120, rel=1e-12)
    perigee, apogee = _altitudes(thesis)
    assert perigee == pytest.approx(1.0e3, abs=1e-3)
    assert apogee == pytest.approx(239.0e3, abs=1e-3)
    _, _, _, _, true = _insert(r, v)
    assert true[O.KEP_ECCENTRICITY] < 1e-12
    assert _altitudes(true)[0] == pytest.approx(120.0e3, abs=1e-3)


def test_horizontal_slow_state_true_insertion_equals_the_thesis_burn():
    """With gamma = 0 the circular velocity is along v: both rules give the same velocity and mass."""
    r, v = _state(V120 - 700.0)
    required, applied, mass_after, v_out, _ = _insert(r, v)
    thesis_v, _ = _thesis_burn(r, v)
    thesis_required, _, thesis_mass, _ = N.circularisation_kernel(
        r, v, 80000.0, EMPTY, ISP, MU_EARTH, G0, np.empty(3), np.empty(O.KEP_SIZE))
    assert required == pytest.approx(700.0, rel=1e-10) and required == pytest.approx(thesis_required, rel=1e-12)
    np.testing.assert_allclose(v_out, thesis_v, rtol=1e-14, atol=1e-9)
    assert mass_after == pytest.approx(thesis_mass, rel=1e-14)


def test_mass_follows_the_rocket_equation_on_a_3_4_5_burn():
    """Horizontal deficit 400 m/s and 300 m/s radial: dV = 500 m/s; 80 t at 465 s -> 80000 exp(-500 / 4560.09) kg."""
    r, v = _state(V120 - 400.0, 300.0)
    required, applied, mass_after, v_out, kep = _insert(r, v)
    assert required == pytest.approx(500.0, rel=1e-11) and applied == required
    assert mass_after == pytest.approx(71692.0405, abs=1e-3)  # 80000 * 0.8961505 by hand
    assert kep[O.KEP_ECCENTRICITY] < 1e-12
    assert np.linalg.norm(v_out - v) == pytest.approx(500.0, rel=1e-11)


def test_faster_than_circular_brakes_to_the_circular_orbit():
    r, v = _state(V120 + 250.0, -40.0)
    required, _, mass_after, v_out, kep = _insert(r, v)
    assert required == pytest.approx(math.hypot(250.0, 40.0), rel=1e-10)
    assert mass_after == pytest.approx(80000.0 * math.exp(-required / (ISP * G0)), rel=1e-14)
    assert np.linalg.norm(v_out) == pytest.approx(V120, rel=1e-14) and kep[O.KEP_ECCENTRICITY] < 1e-12


def test_a_propellant_shortfall_cuts_the_burn_along_vc_minus_v_and_ends_at_the_empty_mass():
    mass = 60000.0  # 32 kg above the empty mass: eq 5.23 gives 465 g0 ln(60000 / 59968) = 2.4327 m/s
    r, v = _climbing(2.0 * DEG, speed=V120 - 300.0)
    required, applied, mass_after, v_out, kep = _insert(r, v, mass=mass)
    full = _insert(r, v)
    assert required == pytest.approx(full[0], rel=1e-14) and required > 300.0
    assert applied == pytest.approx(2.4326979771, rel=1e-9)
    assert mass_after == EMPTY
    dv = v_out - v
    assert np.linalg.norm(dv) == pytest.approx(applied, rel=1e-10)
    direction = full[3] - v
    np.testing.assert_allclose(dv / np.linalg.norm(dv), direction / np.linalg.norm(direction), rtol=0, atol=1e-9)
    assert kep[O.KEP_ECCENTRICITY] > 0.01  # far from circular


def test_at_or_below_the_empty_mass_nothing_burns():
    r, v = _climbing(2.0 * DEG, speed=V120 - 300.0)
    required, applied, mass_after, v_out, _ = _insert(r, v, mass=EMPTY - 10.0)
    assert required > 300.0 and applied == 0.0 and mass_after == EMPTY - 10.0
    np.testing.assert_array_equal(v_out, v)


def test_radial_velocity_falls_back_to_a_due_east_circular_orbit():
    r = R120 * np.array([0.6, 0.0, 0.8])
    v = 900.0 * r / R120  # straight up: no orbital plane
    required, applied, mass_after, v_out, kep = _insert(r, v, empty=1000.0)  # a 7.9 km/s burn
    assert required == pytest.approx(math.hypot(V120, 900.0), rel=1e-14)  # independent of the plane chosen
    assert applied == required and mass_after == pytest.approx(80000.0 * math.exp(-required / (ISP * G0)))
    np.testing.assert_allclose(v_out, [0.0, V120, 0.0], rtol=0, atol=1e-9)  # Z x r points to +Y here
    assert kep[O.KEP_ECCENTRICITY] < 1e-12
    assert kep[O.KEP_INCLINATION] == pytest.approx(math.asin(0.8), abs=1e-12)  # latitude 53.13 deg


def test_zero_velocity_on_the_pole_falls_back_to_the_y_axis():
    r = np.array([0.0, 0.0, R120])
    required, _, _, v_out, kep = _insert(r, np.zeros(3), empty=1000.0)
    assert required == pytest.approx(V120, rel=1e-14)
    np.testing.assert_allclose(v_out, [0.0, V120, 0.0], rtol=0, atol=1e-9)
    assert kep[O.KEP_ECCENTRICITY] < 1e-12


def test_a_zero_radius_is_flagged_not_raised():
    v = np.array([1.0, 2.0, 3.0])
    required, applied, mass_after, v_out, kep = _insert(np.zeros(3), v)
    assert math.isnan(required) and applied == 0.0 and mass_after == 80000.0
    np.testing.assert_array_equal(v_out, v)
    assert np.isnan(kep).all()


# ---------------------------------------------------------------- apsides


def test_orbit_extremes_ellipse_hyperbola_parabola():
    assert N.orbit_extremes(7000.0e3, 0.1, MU_EARTH) == pytest.approx((6300.0e3, 7700.0e3), rel=1e-15)
    perigee, apogee = N.orbit_extremes(-7000.0e3, 1.5, MU_EARTH)
    assert perigee == pytest.approx(3500.0e3, rel=1e-15) and apogee == math.inf
    perigee, apogee = N.orbit_extremes(math.inf, 1.0, MU_EARTH)
    assert math.isnan(perigee) and apogee == math.inf


def test_apsis_altitudes_are_over_the_mean_sphere():
    assert N.apsis_altitudes(R_EARTH_MEAN + 500.0e3, 0.01, MU_EARTH) == pytest.approx(
        (500.0e3 - 0.01 * (R_EARTH_MEAN + 500.0e3), 500.0e3 + 0.01 * (R_EARTH_MEAN + 500.0e3)), rel=1e-14)
    assert N.apsis_altitudes(-8000.0e3, 2.0, MU_EARTH)[1] == math.inf


# ---------------------------------------------------------------- node and inclination errors


@pytest.mark.parametrize("raan_deg, target_deg, expected_deg", [
    (350.0, 10.0, -20.0), (10.0, 350.0, 20.0), (306.0, 306.0, 0.0), (300.0, 306.0, -6.0),
    (180.0, 0.0, 180.0), (0.0, 180.0, 180.0), (540.0, 0.0, 180.0), (100.0, 290.0, 170.0), (100.0, 270.0, -170.0),
])
def test_node_error_is_raan_minus_target_wrapped_into_minus_pi_pi(raan_deg, target_deg, expected_deg):
    assert N.node_error(raan_deg * DEG, target_deg * DEG) == pytest.approx(expected_deg * DEG, abs=1e-12)


def test_a_half_turn_node_error_is_plus_pi_exactly():
    assert N.node_error(math.pi, 0.0) == math.pi and N.node_error(0.0, math.pi) == math.pi


def test_node_error_is_minus_pi_times_the_thesis_raan_objective():
    target = 306.0 * DEG
    for raan in np.linspace(0.0, 2.0 * math.pi, 37, endpoint=False):
        assert N.node_error(raan, target) == pytest.approx(-math.pi * J.raan_objective(target, raan), abs=1e-12)


def test_inclination_error_is_signed():
    assert N.inclination_error(46.0 * DEG, 45.0 * DEG) == pytest.approx(1.0 * DEG, rel=1e-12)
    assert N.inclination_error(44.0 * DEG, 45.0 * DEG) == pytest.approx(-1.0 * DEG, rel=1e-12)


# ---------------------------------------------------------------- plane change angle


def _normal(i, raan):
    return np.array([math.sin(i) * math.sin(raan), -math.sin(i) * math.cos(raan), math.cos(i)])


def test_equal_nodes_give_the_inclination_difference():
    assert N.plane_change_angle(30.0 * DEG, 306.0 * DEG, 45.0 * DEG, 306.0 * DEG) == pytest.approx(15.0 * DEG, rel=1e-13)
    assert N.plane_change_angle(45.0 * DEG, 10.0 * DEG, 30.0 * DEG, 10.0 * DEG) == pytest.approx(15.0 * DEG, rel=1e-13)


def test_a_small_node_change_at_equal_inclination_is_the_node_change_times_sin_i():
    i = 45.0 * DEG
    for d_raan in (1.0e-9, 1.0e-6, 1.0e-3):
        theta = N.plane_change_angle(i, 306.0 * DEG, i, 306.0 * DEG + d_raan)
        assert theta == pytest.approx(d_raan * math.sin(i), rel=max(1e-13, d_raan * d_raan))


@pytest.mark.parametrize("d_raan_deg", [1.0, 15.0, 30.0, 90.0, 170.0])
def test_equal_inclinations_reproduce_eq_8_9(d_raan_deg):
    """2 V sin(theta / 2) = 2 V sin i sin(dOmega / 2) (eq 8.9) for any node change, not only small ones."""
    i, d_raan = 45.0 * DEG, d_raan_deg * DEG
    theta = N.plane_change_angle(i, 306.0 * DEG, i, 306.0 * DEG - d_raan)
    assert N.plane_change_delta_v(V120, theta) == pytest.approx(2.0 * V120 * math.sin(i) * math.sin(0.5 * d_raan),
                                                                rel=1e-12)


def test_plane_change_angle_matches_the_angle_between_the_normals_and_is_symmetric():
    rng = np.random.default_rng(7)
    for _ in range(200):
        i1, i2 = rng.uniform(0.0, math.pi, 2)
        o1, o2 = rng.uniform(0.0, 2.0 * math.pi, 2)
        n1, n2 = _normal(i1, o1), _normal(i2, o2)
        expected = math.atan2(np.linalg.norm(np.cross(n1, n2)), np.dot(n1, n2))
        theta = N.plane_change_angle(i1, o1, i2, o2)
        assert theta == pytest.approx(expected, abs=1e-12)
        assert N.plane_change_angle(i2, o2, i1, o1) == pytest.approx(theta, abs=1e-15)


def test_plane_change_angle_limits():
    assert N.plane_change_angle(0.0, 0.0, 90.0 * DEG, 123.0 * DEG) == pytest.approx(90.0 * DEG, rel=1e-14)
    assert N.plane_change_angle(0.0, 0.0, math.pi, 0.0) == pytest.approx(math.pi, rel=1e-15)
    # the same plane flown the other way round: a half turn
    assert N.plane_change_angle(45.0 * DEG, 0.0, 135.0 * DEG, math.pi) == pytest.approx(math.pi, rel=1e-15)
    assert N.plane_change_angle(45.0 * DEG, 359.0 * DEG, 45.0 * DEG, 1.0 * DEG) == pytest.approx(
        N.plane_change_angle(45.0 * DEG, 0.0, 45.0 * DEG, 2.0 * DEG), rel=1e-12)
    assert N.plane_change_angle(0.3, 1.2, 0.3, 1.2) == 0.0


# ---------------------------------------------------------------- payload on the exact orbit


def test_exact_orbit_payload_hand_worked():
    """1 deg plane error at 7836.3 m/s: dV = 136.77 m/s; from 65 t at 450 s that is 1983.6 kg off a 5 t payload."""
    theta = 1.0 * DEG
    assert N.plane_change_delta_v(7836.3, theta) == pytest.approx(136.7675, abs=1e-4)
    assert N.plane_change_propellant(65000.0, 136.76750025181533) == pytest.approx(1983.584, abs=1e-3)
    assert N.exact_orbit_payload(5000.0, 65000.0, 7836.3, theta) == pytest.approx(3016.416, abs=1e-3)


def test_exact_orbit_payload_defaults_to_450_s_and_goes_negative_when_the_burn_costs_more():
    assert N.NODE_CHANGE_SPECIFIC_IMPULSE == 450.0
    theta = 1.0 * DEG
    assert N.exact_orbit_payload(5000.0, 65000.0, 7836.3, theta) == N.exact_orbit_payload(
        5000.0, 65000.0, 7836.3, theta, 450.0, G0)
    assert N.exact_orbit_payload(5000.0, 65000.0, 7836.3, theta, 465.0, G0) > N.exact_orbit_payload(
        5000.0, 65000.0, 7836.3, theta)
    assert N.exact_orbit_payload(5000.0, 65000.0, 7836.3, 0.0) == 5000.0
    assert N.exact_orbit_payload(1000.0, 65000.0, 7836.3, theta) == pytest.approx(1000.0 - 1983.584, abs=1e-3)


def test_exact_orbit_payload_of_a_pure_node_error_uses_eq_8_9_and_8_10():
    i, d_raan, mass = 45.0 * DEG, 2.0 * DEG, 62000.0
    theta = N.plane_change_angle(i, 306.0 * DEG, i, 308.0 * DEG)
    dv = 2.0 * V120 * math.sin(i) * math.sin(0.5 * d_raan)  # eq 8.9
    propellant = mass - mass / math.exp(dv / (450.0 * G0))  # eq 8.10: M_0 - M_f
    assert N.exact_orbit_payload(4000.0, mass, V120, theta) == pytest.approx(4000.0 - propellant, rel=1e-12)
