"""Reference trajectory (thesis sections 5.3, 7.1.4): Hermite spline, node derivatives, heading law."""

import math

import numpy as np
import pytest

from nasp_drake.model import flight_state as S
from nasp_drake.model import orbit as O
from nasp_drake.model.environment.earth import OMEGA_EARTH, R_EARTH_MEAN
from nasp_drake.gnc import reference as R

DEG = math.pi / 180.0
V_CIRC = O.circular_speed(R_EARTH_MEAN + 120.0e3)
V_E = OMEGA_EARTH * R_EARTH_MEAN


def _dense(x, y, d, n=4001, margin=0.0):
    xs = np.linspace(x[0] - margin, x[-1] + margin, n)
    out = np.empty(n)
    R.hermite_eval_array(x, y, d, xs, out)
    return xs, out


# ---------------------------------------------------------------- node derivatives


def test_weighted_derivative_uses_the_smaller_slope_in_both_orders():
    # eqs 7.9/7.10 as printed repeat one condition; the intent is symmetric in the two slopes
    assert R.weighted_node_derivative(1.0, 3.0) == pytest.approx((1.0 + 2.0) / 2.0)
    assert R.weighted_node_derivative(3.0, 1.0) == pytest.approx((1.0 + 2.0) / 2.0)
    assert R.weighted_node_derivative(-1.0, -3.0) == pytest.approx(-1.5)
    assert R.weighted_node_derivative(-3.0, -1.0) == pytest.approx(-1.5)
    assert R.weighted_node_derivative(2.0, 2.0) == 2.0


def test_opposite_or_zero_slopes_give_zero_derivative():
    for rule in (R.weighted_node_derivative, R.unweighted_node_derivative):
        assert rule(1.0, -2.0) == 0.0
        assert rule(-1.0, 2.0) == 0.0
        assert rule(0.0, 2.0) == 0.0
        assert rule(0.0, -2.0) == 0.0
        assert rule(-2.0, 0.0) == 0.0
    x = np.array([0.0, 1.0, 2.0])
    d = R.hermite_node_derivatives(x, np.array([0.0, 1.0, 0.0]), -math.inf)
    assert d[1] == 0.0
    xs, ys = _dense(x, np.array([0.0, 1.0, 0.0]), d)
    assert ys.max() == pytest.approx(1.0, abs=1e-15)  # peak at the node, no overshoot


def test_unweighted_rule_eq_7_12_takes_the_slope_towards_the_lower_neighbour():
    assert R.unweighted_node_derivative(1.0, 3.0) == 1.0  # both rising: left slope
    assert R.unweighted_node_derivative(-3.0, -1.0) == -1.0  # both falling: right slope


def test_end_nodes_take_the_one_sided_slope():
    x = np.array([0.0, 1.0, 3.0])
    y = np.array([1.0, 3.0, 4.0])
    for threshold in (-math.inf, math.inf):
        d = R.hermite_node_derivatives(x, y, threshold)
        assert d[0] == 2.0 and d[2] == 0.5
    assert R.hermite_node_derivatives(np.array([5.0]), np.array([2.0]), -math.inf)[0] == 0.0


def test_threshold_selects_the_rule_per_node():
    x = np.array([0.0, 1.0, 2.0])
    d_weighted = R.hermite_node_derivatives(x, np.array([0.0, 1.0, 4.0]), 0.5)  # y1 = 1 >= 0.5
    d_unweighted = R.hermite_node_derivatives(x, np.array([0.0, 1.0, 4.0]), 2.0)  # y1 = 1 < 2
    assert d_weighted[1] == pytest.approx(1.5)
    assert d_unweighted[1] == 1.0


# ---------------------------------------------------------------- spline


def test_spline_passes_through_the_nodes_and_holds_outside():
    x = np.array([0.0, 10e3, 20e3, 30e3, 40e3, 47e3])
    y = np.array([20.0, 25.0, 3.0, 0.3, 0.4, 0.2]) * DEG
    for threshold in (R.GAMMA_UNWEIGHTED_BELOW, -math.inf):
        d = R.hermite_node_derivatives(x, y, threshold)
        for xk, yk in zip(x, y):
            assert R.hermite_eval(x, y, d, xk) == pytest.approx(yk, abs=1e-15)
        assert R.hermite_eval(x, y, d, -500.0) == y[0]
        assert R.hermite_eval(x, y, d, 90e3) == y[-1]


def test_monotone_data_give_a_monotone_curve_without_overshoot():
    # adjacent slopes within a factor 9 (module docstring): inside the Fritsch-Carlson box
    x = np.array([0.0, 10e3, 20e3, 30e3, 40e3, 55e3])
    for y in (np.array([5.0, 20.0, 26.0, 28.0, 35.0, 37.0]), np.array([40.0, 30.0, 22.0, 20.0, 19.0, 15.0])):
        y = y * DEG
        d = R.hermite_node_derivatives(x, y, -math.inf)
        _, ys = _dense(x, y, d, n=20001)
        steps = np.diff(ys) * math.copysign(1.0, y[-1] - y[0])
        assert steps.min() >= -1e-15
        assert ys.min() >= y.min() - 1e-15 and ys.max() <= y.max() + 1e-15


def test_linear_data_are_reproduced_exactly():
    x = np.array([0.0, 7.0, 10.0, 25.0, 40.0])
    y = 0.3 - 0.02 * x
    d = R.hermite_node_derivatives(x, y, -math.inf)
    np.testing.assert_allclose(d, -0.02, rtol=1e-13)
    xs, ys = _dense(x, y, d, n=501)
    np.testing.assert_allclose(ys, 0.3 - 0.02 * xs, rtol=0, atol=1e-14)


def test_eq_7_12_keeps_a_low_flight_path_angle_from_turning_negative():
    # the thesis's reason for eq 7.12: weighting lets gamma dip below zero after a steep drop
    x = np.array([0.0, 10e3, 20e3, 30e3, 40e3, 48e3])
    y = np.array([40.0, 30.0, 0.5, 0.2, 0.1, 0.05]) * DEG
    _, weighted = _dense(x, y, R.hermite_node_derivatives(x, y, -math.inf), n=20001)
    d = np.empty(6)
    R.gamma_node_derivatives_kernel(x, y, d)
    _, reference = _dense(x, y, d, n=20001)
    assert weighted.min() < 0.0
    assert reference.min() >= y.min() - 1e-15


def test_coincident_nodes_jump_without_nan():
    # pull-up altitude at the bottom of its range, 40 km: nodes 5 and 6 coincide
    gamma = np.array([5.0, 20.0, 10.0, 4.0, 2.0, 1.0]) * DEG
    traj = R.reference_trajectory(gamma, np.array([2.0, 3.0, 1.0]) * DEG, 40e3, 60e3)
    assert np.all(np.isfinite(traj.gamma_derivatives)) and np.all(np.isfinite(traj.alpha_derivatives))
    assert traj.gamma(40e3 - 1e-6) == pytest.approx(2.0 * DEG, abs=1e-9)
    assert traj.gamma(40e3) == pytest.approx(1.0 * DEG)
    assert traj.alpha(60e3) == pytest.approx(1.0 * DEG) and traj.alpha(70e3) == pytest.approx(1.0 * DEG)
    assert all(math.isfinite(traj.alpha(h)) for h in np.linspace(30e3, 90e3, 301))


def test_reference_trajectory_nodes():
    traj = R.reference_trajectory(np.linspace(20.0, 1.0, 6) * DEG, np.array([1.0, 4.0, 2.0]) * DEG, 48e3, 72e3)
    np.testing.assert_array_equal(traj.gamma_altitudes, [0.0, 10e3, 20e3, 30e3, 40e3, 48e3])
    np.testing.assert_array_equal(traj.alpha_altitudes, [48e3, 60e3, 72e3])
    assert traj.alpha(48e3) == pytest.approx(1.0 * DEG) and traj.alpha(60e3) == pytest.approx(4.0 * DEG)
    assert traj.alpha(30e3) == pytest.approx(1.0 * DEG)  # held below the first node
    assert traj.gamma(55e3) == pytest.approx(1.0 * DEG)  # held above the pull-up node
    with pytest.raises(ValueError):
        R.reference_trajectory(np.zeros(6), np.zeros(3), 35e3, 70e3)  # pull-up below the 40 km node
    with pytest.raises(ValueError):
        R.reference_trajectory(np.zeros(5), np.zeros(3), 50e3, 70e3)


# ---------------------------------------------------------------- inclination deviation


@pytest.mark.parametrize("steepness", [2.0, 3.5, 5.0, -2.0, -5.0])
@pytest.mark.parametrize("half_point", [0.1, 0.45, 0.9])
def test_deviation_curve_end_points_half_point_and_monotone(steepness, half_point):
    h_pull_up = 48e3
    di0 = 30.0 * DEG
    f = lambda x: R.inclination_deviation(x * h_pull_up, h_pull_up, di0, steepness, half_point)  # noqa: E731
    assert f(0.0) == di0
    assert f(1.0) == 0.0
    assert f(half_point) == pytest.approx(di0 / 2.0, rel=1e-12)
    assert f(-0.2) == di0 and f(1.3) == 0.0
    values = np.array([f(x) for x in np.linspace(0.0, 1.0, 2001)])
    assert np.all(np.isfinite(values))
    assert np.all(np.diff(values) <= 0.0)
    # continuous at the exactly handled end points
    assert f(1e-12) == pytest.approx(di0, rel=1e-5) and f(1.0 - 1e-12) == pytest.approx(0.0, abs=1e-5 * di0)


def test_deviation_sign_of_b_is_ignored_and_negative_deviation_scales():
    for x in (0.2, 0.5, 0.8):
        plus = R.inclination_deviation(x * 50e3, 50e3, 20.0 * DEG, 3.0, 0.6)
        assert R.inclination_deviation(x * 50e3, 50e3, 20.0 * DEG, -3.0, 0.6) == plus
        assert R.inclination_deviation(x * 50e3, 50e3, -20.0 * DEG, 3.0, 0.6) == -plus
    # steeper b: closer to a step at x_1/2
    steep, gentle = (R.inclination_deviation(0.3 * 50e3, 50e3, 1.0, b, 0.6) for b in (5.0, 2.0))
    assert steep > gentle


# ---------------------------------------------------------------- heading


def test_zero_deviation_at_the_equator_gives_the_eq_5_16_launch_heading():
    chi = R.commanded_heading(0.0, 0.0, 45.0 * DEG, 50e3, 0.0, 3.0, 0.5, V_CIRC, V_E)
    assert chi == pytest.approx(S.ground_heading_for_inclination(45.0 * DEG, 0.0, V_CIRC, V_E), abs=1e-14)
    assert math.degrees(chi) == pytest.approx(42.49, abs=0.01)
    assert R.HeadingLaw().heading(0.0, 0.0) == pytest.approx(chi, abs=1e-14)


def test_positive_deviation_launches_north_negative_east():
    north = R.commanded_heading(0.0, 0.0, 45.0 * DEG, 50e3, 45.0 * DEG, 3.0, 0.5, V_CIRC, V_E)
    east = R.commanded_heading(0.0, 0.0, 45.0 * DEG, 50e3, -45.0 * DEG, 3.0, 0.5, V_CIRC, V_E)
    assert abs(math.degrees(north)) < 5.0  # i = 90 deg: chi_I = 0, Earth rotation turns it 3.4 deg west
    assert north == pytest.approx(math.atan2(-V_E, V_CIRC), abs=1e-12)
    assert math.degrees(east) == pytest.approx(90.0, abs=1e-9)  # i = 0: due east
    # and the deviation has gone at the pull-up altitude
    at_pull_up = R.commanded_heading(50e3, 0.0, 45.0 * DEG, 50e3, 45.0 * DEG, 3.0, 0.5, V_CIRC, V_E)
    assert at_pull_up == pytest.approx(S.ground_heading_for_inclination(45.0 * DEG, 0.0, V_CIRC, V_E), abs=1e-14)


@pytest.mark.parametrize("inclination_deg, latitude_deg", [(50.0, 20.0), (30.0, 0.0), (80.0, -35.0), (28.5, 28.0)])
def test_standard_relation_puts_the_inertial_velocity_into_the_inclination(inclination_deg, latitude_deg):
    i, lat = inclination_deg * DEG, latitude_deg * DEG
    chi = R.inertial_heading_for_inclination(i, lat)
    north = np.array([-math.sin(lat), 0.0, math.cos(lat)])
    east = np.array([0.0, 1.0, 0.0])
    r = (R_EARTH_MEAN + 50e3) * np.array([math.cos(lat), 0.0, math.sin(lat)])
    v = 7000.0 * (math.cos(chi) * north + math.sin(chi) * east)
    assert O.kepler_elements(r, v).inclination == pytest.approx(i, abs=1e-12)
    # the printed sin i (eq 5.24) would not, except at 45 deg
    assert R.inertial_heading_for_inclination(30.0 * DEG, 0.0) == pytest.approx(60.0 * DEG)


def test_latitude_above_the_commanded_inclination_is_clipped():
    chi_inertial = R.inertial_heading_for_inclination(30.0 * DEG, 40.0 * DEG)
    assert chi_inertial == pytest.approx(90.0 * DEG)
    chi = R.ground_heading_for_inclination_cos_i(30.0 * DEG, 40.0 * DEG, V_CIRC, V_E)
    assert math.isfinite(chi) and chi == pytest.approx(90.0 * DEG)


def test_heading_law_validates_its_parameters():
    with pytest.raises(ValueError):
        R.HeadingLaw(half_point=1.0).heading(0.0, 0.0)
    with pytest.raises(ValueError):
        R.HeadingLaw(pull_up_altitude=0.0).deviation(0.0)
    law = R.HeadingLaw(initial_deviation=10.0 * DEG, half_point=0.4, pull_up_altitude=48e3)
    assert law.deviation(0.4 * 48e3) == pytest.approx(5.0 * DEG)
