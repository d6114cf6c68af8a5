"""Point-mass + J2 gravity: gradient of the potential, symmetry, limits."""

import numpy as np
import pytest

from nasp_drake.model.environment import (J2_EARTH, MU_EARTH, R_EARTH_MEAN, R_J2_REFERENCE, gravity_acceleration,
                                          gravity_potential)


def _random_positions(n, seed=1):
    rng = np.random.default_rng(seed)
    directions = rng.normal(size=(n, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    radii = rng.uniform(R_EARTH_MEAN, R_EARTH_MEAN + 2.0e6, size=n)
    return directions * radii[:, None]


def test_acceleration_is_gradient_of_potential():
    h = 1.0  # m; central differences of U ~ 6e7 m^2/s^2 keep ~1e-8 relative accuracy
    for r in _random_positions(20):
        numeric = np.array([(gravity_potential(r + h * e) - gravity_potential(r - h * e)) / (2 * h)
                            for e in np.eye(3)])
        analytic = gravity_acceleration(r)
        assert np.allclose(numeric, analytic, rtol=0, atol=1e-6 * np.linalg.norm(analytic))


def test_j2_part_is_gradient_of_j2_potential():
    """The J2 term alone (1e-3 of the total) also matches the gradient of its own potential."""
    h = 1.0
    for r in _random_positions(10, seed=2):
        j2_acc = gravity_acceleration(r) - gravity_acceleration(r, j2=0.0)
        j2_pot = lambda p: gravity_potential(p) - gravity_potential(p, j2=0.0)
        numeric = np.array([(j2_pot(r + h * e) - j2_pot(r - h * e)) / (2 * h) for e in np.eye(3)])
        assert np.allclose(numeric, j2_acc, rtol=1e-4, atol=1e-9)


def test_symmetry_about_equator_and_axis():
    r = np.array([4.0e6, 2.5e6, 3.0e6])
    g = gravity_acceleration(r)
    mirrored = gravity_acceleration(r * np.array([1, 1, -1]))
    assert np.allclose(mirrored, g * np.array([1, 1, -1]), rtol=1e-14)
    # rotation about the polar axis: zonal field rotates with the position
    c, s = np.cos(0.7), np.sin(0.7)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    assert np.allclose(gravity_acceleration(rz @ r), rz @ g, rtol=1e-13)


def test_point_mass_limit_and_known_values():
    r = np.array([R_EARTH_MEAN, 0.0, 0.0])
    g0 = gravity_acceleration(r, j2=0.0)
    assert np.allclose(g0, [-MU_EARTH / R_EARTH_MEAN**2, 0, 0], rtol=1e-14)
    # at the equator J2 adds 3/2 J2 (R/r)^2 of the central term, pulling inward
    g = gravity_acceleration(r)
    expected = -MU_EARTH / R_EARTH_MEAN**2 * (1 + 1.5 * J2_EARTH * (R_J2_REFERENCE / R_EARTH_MEAN) ** 2)
    assert g[0] == pytest.approx(expected, rel=1e-13)
    # at the pole J2 weakens the central term by 3 J2 (R/r)^2
    gp = gravity_acceleration(np.array([0.0, 0.0, R_EARTH_MEAN]))
    expected_pole = -MU_EARTH / R_EARTH_MEAN**2 * (1 - 3.0 * J2_EARTH * (R_J2_REFERENCE / R_EARTH_MEAN) ** 2)
    assert gp[2] == pytest.approx(expected_pole, rel=1e-13)
    # far away the J2 correction vanishes as (R/r)^2
    far = np.array([0.0, 4.0e8, 1.0e8])
    rel = np.linalg.norm(gravity_acceleration(far) - gravity_acceleration(far, j2=0.0)) / np.linalg.norm(gravity_acceleration(far))
    assert rel < 1e-6


def test_array_shapes_and_bad_input():
    pos = _random_positions(5)
    assert gravity_acceleration(pos).shape == (5, 3)
    assert np.allclose(gravity_acceleration(pos)[2], gravity_acceleration(pos[2]))
    with pytest.raises(ValueError, match="3-vector"):
        gravity_acceleration([1.0, 2.0])
    with pytest.raises(ValueError, match="NaN"):
        gravity_acceleration([np.nan, 0.0, 7e6])
    with pytest.raises(ValueError, match="100 km"):
        gravity_acceleration([0.0, 0.0, 0.0])
