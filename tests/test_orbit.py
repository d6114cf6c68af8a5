"""Kepler elements <-> Cartesian state, circular speed."""

import math

import numpy as np
import pytest

from nasp_drake.model import orbit as O
from nasp_drake.model.environment.earth import MU_EARTH, R_EARTH_MEAN

RNG = np.random.default_rng(306)


def _angle_error(a, b):
    return abs(math.remainder(a - b, 2.0 * math.pi))


def test_circular_speed_at_120_km_table_8_11():
    assert O.circular_speed(R_EARTH_MEAN + 120e3) == pytest.approx(7836.3, abs=0.1)
    assert O.circular_speed(1.0, 4.0) == 2.0


def test_layout_constants_match_named_tuple():
    for index, field in enumerate(O.KeplerElements._fields):
        const = {"semi_major_axis": "KEP_SEMI_MAJOR_AXIS", "arg_pericentre": "KEP_ARG_PERICENTRE",
                 "raan": "KEP_RAAN"}.get(field, "KEP_" + field.upper())
        assert getattr(O, const) == index
    assert O.KEP_SIZE == len(O.KeplerElements._fields)


def test_round_trip_elements_state_elements():
    for _ in range(500):
        a = RNG.uniform(6.4e6, 4.0e7)
        e = RNG.uniform(0.01, 0.8)
        i = RNG.uniform(0.05, math.pi - 0.05)
        raan, argp, nu = RNG.uniform(0.0, 2 * math.pi, 3)
        r, v = O.kepler_to_cartesian_kernel(a, e, i, raan, argp, nu, MU_EARTH)
        el = O.kepler_elements(r, v)
        assert el.semi_major_axis == pytest.approx(a, rel=1e-12)
        assert abs(el.eccentricity - e) < 1e-10
        assert abs(el.inclination - i) < 1e-10
        assert _angle_error(el.raan, raan) < 1e-10
        assert _angle_error(el.arg_pericentre, argp) < 1e-10
        assert _angle_error(el.true_anomaly, nu) < 1e-10
        for angle in (el.raan, el.arg_pericentre, el.true_anomaly, el.mean_anomaly):
            assert 0.0 <= angle < 2 * math.pi
        assert _angle_error(O.true_anomaly_from_mean(el.mean_anomaly, e), nu) < 1e-10


def test_round_trip_state_elements_state_including_singular_orbits():
    states = []
    for _ in range(200):
        r = RNG.normal(size=3)
        r *= RNG.uniform(6.4e6, 1e7) / np.linalg.norm(r)
        v = RNG.normal(size=3) * 3000.0
        states.append((r, v))
    vc = O.circular_speed(7e6)
    states += [
        (np.array([7e6, 0.0, 0.0]), np.array([0.0, vc, 0.0])),  # circular equatorial
        (np.array([0.0, 7e6, 0.0]), np.array([-vc, 0.0, 0.0])),
        (np.array([7e6, 0.0, 0.0]), np.array([0.0, -vc, 0.0])),  # retrograde equatorial
        (np.array([7e6, 0.0, 0.0]), np.array([0.0, vc * 0.7, vc * 0.7])),  # circular-ish inclined
        (np.array([7e6, 0.0, 0.0]), np.array([0.0, 1.2 * vc, 0.0])),  # elliptic equatorial
        (np.array([7e6, 1e6, 0.0]), np.array([0.0, 2.0 * vc, 1000.0])),  # hyperbolic
    ]
    for r, v in states:
        el = O.kepler_elements(r, v)
        assert all(math.isfinite(x) for x in el), el
        r2, v2 = O.cartesian_state(el)
        np.testing.assert_allclose(r2, r, rtol=0, atol=1e-6 * np.linalg.norm(r))
        np.testing.assert_allclose(v2, v, rtol=0, atol=1e-6 * np.linalg.norm(v))


def test_circular_equatorial_conventions():
    vc = O.circular_speed(7e6)
    el = O.kepler_elements([0.0, 7e6, 0.0], [-vc, 0.0, 0.0])
    assert el.eccentricity < 1e-12
    assert el.inclination == 0.0 and el.raan == 0.0 and el.arg_pericentre == 0.0
    assert el.true_anomaly == pytest.approx(math.pi / 2, abs=1e-12)  # true longitude
    assert el.semi_major_axis == pytest.approx(7e6, rel=1e-12)
    # retrograde: i = pi, longitude measured in the direction of motion
    el = O.kepler_elements([0.0, 7e6, 0.0], [vc, 0.0, 0.0])
    assert el.inclination == pytest.approx(math.pi, abs=1e-15)
    assert el.true_anomaly == pytest.approx(3 * math.pi / 2, abs=1e-12)


def test_circular_inclined_uses_argument_of_latitude():
    vc = O.circular_speed(7e6)
    i = math.radians(45.0)
    u = math.radians(30.0)  # argument of latitude from the node at RAAN = 0
    r = 7e6 * np.array([math.cos(u), math.sin(u) * math.cos(i), math.sin(u) * math.sin(i)])
    v = vc * np.array([-math.sin(u), math.cos(u) * math.cos(i), math.cos(u) * math.sin(i)])
    el = O.kepler_elements(r, v)
    assert el.eccentricity < 1e-12
    assert el.arg_pericentre == 0.0
    assert el.inclination == pytest.approx(i, abs=1e-14)
    assert _angle_error(el.raan, 0.0) < 1e-14
    assert el.true_anomaly == pytest.approx(u, abs=1e-12)
    assert el.mean_anomaly == pytest.approx(u, abs=1e-12)


def test_pericentre_state_by_hand():
    rp, e = 6.6e6, 0.3
    vp = math.sqrt(MU_EARTH * (1 + e) / rp)
    el = O.kepler_elements([rp, 0.0, 0.0], [0.0, 0.0, vp])  # polar orbit, pericentre at the node
    assert el.eccentricity == pytest.approx(e, abs=1e-14)
    assert el.semi_major_axis == pytest.approx(rp / (1 - e), rel=1e-13)
    assert el.inclination == pytest.approx(math.pi / 2, abs=1e-15)
    assert _angle_error(el.raan, 0.0) < 1e-15
    assert _angle_error(el.arg_pericentre, 0.0) < 1e-14
    assert _angle_error(el.true_anomaly, 0.0) < 1e-14
    assert _angle_error(el.mean_anomaly, 0.0) < 1e-14


def test_mean_anomaly_and_kepler_equation():
    for e in (0.0, 0.1, 0.5, 0.9, 0.99):
        for nu in np.linspace(0.0, 2 * math.pi, 37, endpoint=False):
            m = O.mean_anomaly_from_true(nu, e)
            assert 0.0 <= m < 2 * math.pi
            assert _angle_error(O.true_anomaly_from_mean(m, e), nu) < 1e-10
    assert O.mean_anomaly_from_true(1.0, 0.0) == pytest.approx(1.0, abs=1e-15)
    assert O.mean_anomaly_from_true(0.5, 1.0) == pytest.approx(math.tan(0.25) + math.tan(0.25) ** 3 / 3)
    assert O.mean_anomaly_from_true(0.5, 2.0) > 0.0


def test_mean_motion_period():
    a = R_EARTH_MEAN + 120e3
    period = 2 * math.pi / O.mean_motion(a)
    assert period == pytest.approx(2 * math.pi * a / O.circular_speed(a), rel=1e-14)


def test_wrapper_validates_shapes():
    with pytest.raises(ValueError):
        O.kepler_elements([1.0, 2.0], [0.0, 1.0, 0.0])
