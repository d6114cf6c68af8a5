"""Frame transformations (thesis eqs 3.11-3.23) and the quaternion convention."""

import math

import numpy as np
import pytest

from nasp_drake.model import frames as F
from nasp_drake.model.environment.earth import OMEGA_EARTH

RNG = np.random.default_rng(20220301)


def _angles(n):
    return RNG.uniform(-math.pi, math.pi, size=(n, 8))


def _is_rotation(c, tol=1e-14):
    assert c.shape == (3, 3)
    np.testing.assert_allclose(c @ c.T, np.eye(3), atol=tol)
    np.testing.assert_allclose(c.T @ c, np.eye(3), atol=tol)
    assert abs(np.linalg.det(c) - 1.0) < tol


def _named_matrices(a):
    th, lon, lat, gam, chi, alp, bet, ban = a
    return [
        F.C_x(th), F.C_y(th), F.C_z(th),
        F.C_B_P(alp, bet), F.C_A_B(alp, bet), F.C_B_A(alp, bet),
        F.C_TG_AG(ban), F.C_AG_TG(ban), F.C_V_TG(gam, chi), F.C_TG_V(gam, chi),
        F.C_R_V(lon, lat), F.C_V_R(lon, lat), F.C_I_R(th), F.C_R_I(th),
        F.C_TG_B(alp, bet, ban), F.C_V_B(gam, chi, alp, bet, ban),
        F.C_I_B(th, lon, lat, gam, chi, alp, bet, ban), F.C_B_I(th, lon, lat, gam, chi, alp, bet, ban),
    ]


def test_all_transformations_are_proper_rotations():
    for a in _angles(50):
        for c in _named_matrices(a):
            _is_rotation(c)


def test_inverse_pairs_are_transposes():
    for th, lon, lat, gam, chi, alp, bet, ban in _angles(20):
        np.testing.assert_allclose(F.C_B_A(alp, bet), F.C_A_B(alp, bet).T, atol=1e-15)
        np.testing.assert_allclose(F.C_AG_TG(ban), F.C_TG_AG(ban).T, atol=1e-15)
        np.testing.assert_allclose(F.C_TG_V(gam, chi), F.C_V_TG(gam, chi).T, atol=1e-15)
        np.testing.assert_allclose(F.C_V_R(lon, lat), F.C_R_V(lon, lat).T, atol=1e-15)
        np.testing.assert_allclose(F.C_R_I(th), F.C_I_R(th).T, atol=1e-15)
        np.testing.assert_allclose(
            F.C_B_I(th, lon, lat, gam, chi, alp, bet, ban),
            F.C_I_B(th, lon, lat, gam, chi, alp, bet, ban).T,
            atol=1e-15,
        )


def test_unit_rotations_match_eqs_3_11_to_3_13_and_are_passive():
    a = 0.3
    c, s = math.cos(a), math.sin(a)
    np.testing.assert_allclose(F.C_x(a), [[1, 0, 0], [0, c, s], [0, -s, c]], atol=1e-16)
    np.testing.assert_allclose(F.C_y(a), [[c, 0, -s], [0, 1, 0], [s, 0, c]], atol=1e-16)
    np.testing.assert_allclose(F.C_z(a), [[c, s, 0], [-s, c, 0], [0, 0, 1]], atol=1e-16)
    # passive: frame B is A turned by +a about z, so A's x-axis appears at -a in B
    np.testing.assert_allclose(F.C_z(a) @ [1.0, 0.0, 0.0], [c, -s, 0.0], atol=1e-16)


def test_named_matrices_match_printed_thesis_forms():
    alp, bet, ban, gam, chi, lon, lat, eps, psi, th = 0.1, -0.2, 0.7, 0.3, 1.1, 0.4, -0.5, 0.05, -0.03, 2.0
    ca, sa, cb, sb = math.cos(alp), math.sin(alp), math.cos(bet), math.sin(bet)
    np.testing.assert_allclose(  # eq 3.17
        F.C_B_P(eps, psi),
        [[math.cos(psi) * math.cos(eps), -math.sin(psi), math.cos(psi) * math.sin(eps)],
         [math.sin(psi) * math.cos(eps), math.cos(psi), math.sin(psi) * math.sin(eps)],
         [-math.sin(eps), 0.0, math.cos(eps)]], atol=1e-15)
    np.testing.assert_allclose(  # eq 3.18
        F.C_A_B(alp, bet), [[ca * cb, sb, sa * cb], [-ca * sb, cb, -sa * sb], [-sa, 0.0, ca]], atol=1e-15)
    cs, ss = math.cos(ban), math.sin(ban)
    np.testing.assert_allclose(F.C_TG_AG(-ban), [[1, 0, 0], [0, cs, ss], [0, -ss, cs]], atol=1e-15)  # eq 3.19 with the bank sign corrected (frames docstring)
    cg, sg, cc, sc = math.cos(gam), math.sin(gam), math.cos(chi), math.sin(chi)
    np.testing.assert_allclose(  # eq 3.20
        F.C_V_TG(gam, chi), [[cc * cg, -sc, cc * sg], [sc * cg, cc, sc * sg], [-sg, 0.0, cg]], atol=1e-15)
    ct, st, cd, sd = math.cos(lon), math.sin(lon), math.cos(lat), math.sin(lat)
    np.testing.assert_allclose(  # eq 3.21 with element (3,3) = -sin(latitude) (printed +sin: typo)
        F.C_R_V(lon, lat), [[-ct * sd, -st, -ct * cd], [-st * sd, ct, -st * cd], [cd, 0.0, -sd]], atol=1e-15)
    np.testing.assert_allclose(  # eq 3.22
        F.C_I_R(th), [[math.cos(th), -math.sin(th), 0], [math.sin(th), math.cos(th), 0], [0, 0, 1]], atol=1e-15)


def test_vertical_frame_axes_point_north_east_down():
    lon, lat = 0.8, 0.6
    c = F.C_R_V(lon, lat)
    radial = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    east = np.array([-math.sin(lon), math.cos(lon), 0.0])
    north = np.cross(radial, east)
    np.testing.assert_allclose(c[:, 0], north, atol=1e-15)
    np.testing.assert_allclose(c[:, 1], east, atol=1e-15)
    np.testing.assert_allclose(c[:, 2], -radial, atol=1e-15)


def test_heading_90_deg_at_equator_points_east():
    for lon in (0.0, 0.4089, 2.5):
        direction_R = F.C_R_V(lon, 0.0) @ F.C_V_TG(0.0, math.pi / 2) @ [1.0, 0.0, 0.0]
        np.testing.assert_allclose(direction_R, [-math.sin(lon), math.cos(lon), 0.0], atol=1e-15)
    # and heading 0 points north, a positive flight-path angle climbs
    np.testing.assert_allclose(F.C_V_TG(0.0, 0.0) @ [1.0, 0, 0], [1.0, 0.0, 0.0], atol=1e-15)
    assert (F.C_V_TG(0.2, 0.0) @ [1.0, 0, 0])[2] < 0.0


def test_velocity_in_body_axes_follows_alpha_and_beta():
    alp, bet = 0.1, 0.05
    v_B = F.C_B_A(alp, bet) @ [1.0, 0.0, 0.0]
    np.testing.assert_allclose(
        v_B, [math.cos(alp) * math.cos(bet), math.sin(bet), math.sin(alp) * math.cos(bet)], atol=1e-16)


def test_positive_bank_tilts_lift_to_the_right():
    """Right wing down: the lift (along -Z_AG) gains a +Y_TG component (see frames docstring on eq 3.19)."""
    ban = 0.5
    lift_TG = F.C_TG_AG(ban) @ [0.0, 0.0, -1.0]
    np.testing.assert_allclose(lift_TG, [0.0, math.sin(ban), -math.cos(ban)], atol=1e-16)


def test_composition_eq_3_23():
    th, lon, lat, gam, chi, alp, bet, ban = _angles(1)[0]
    expected = (F.C_I_R(th) @ F.C_R_V(lon, lat) @ F.C_V_TG(gam, chi) @ F.C_TG_AG(ban) @ F.C_A_B(alp, bet))
    np.testing.assert_allclose(F.C_I_B(th, lon, lat, gam, chi, alp, bet, ban), expected, atol=1e-14)
    np.testing.assert_allclose(
        F.C_V_B(gam, chi, alp, bet, ban), F.C_V_TG(gam, chi) @ F.C_TG_AG(ban) @ F.C_A_B(alp, bet), atol=1e-14)


def test_earth_rotation_angle():
    assert F.earth_rotation_angle(0.0, 0.0) == 0.0
    assert F.earth_rotation_angle(100.0, 3600.0) == pytest.approx(OMEGA_EARTH * 3700.0, rel=1e-15)
    assert F.earth_rotation_angle(0.0, 0.0, OMEGA_EARTH, F.EARTH_ROTATION_ANGLE_J2000) == pytest.approx(
        math.radians(280.46061837504), rel=1e-12)


def test_wrap():
    for a in RNG.uniform(-50, 50, 200):
        w = F.wrap_two_pi(a)
        assert 0.0 <= w < 2 * math.pi
        assert abs(math.remainder(w - a, 2 * math.pi)) < 1e-12
        p = F.wrap_pi(a)
        assert -math.pi <= p < math.pi
        assert abs(math.remainder(p - a, 2 * math.pi)) < 1e-12


# ---------------------------------------------------------------- quaternions


def _random_quaternions(n):
    q = RNG.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1)[:, None]


def test_matrix_from_quaternion_matches_drake():
    from pydrake.common.eigen_geometry import Quaternion

    for q in _random_quaternions(100):
        expected = Quaternion(w=q[0], x=q[1], y=q[2], z=q[3]).rotation()
        c = F.matrix_from_quaternion(q)
        np.testing.assert_allclose(c, expected, atol=1e-14)
        _is_rotation(c)


def test_quaternion_from_matrix_matches_drake_and_has_nonnegative_w():
    from pydrake.math import RotationMatrix

    for a in _angles(100):
        c = F.C_I_B(*a)
        q = F.quaternion_from_matrix(c)
        assert q[0] >= 0.0
        assert abs(np.linalg.norm(q) - 1.0) < 1e-15
        np.testing.assert_allclose(F.matrix_from_quaternion(q), c, atol=1e-14)
        dq = RotationMatrix(c).ToQuaternion().wxyz()
        dq = dq if dq[0] >= 0 else -dq
        np.testing.assert_allclose(q, dq, atol=1e-14)


def test_quaternion_round_trip():
    for q in _random_quaternions(200):
        q_back = F.quaternion_from_matrix(F.matrix_from_quaternion(q))
        np.testing.assert_allclose(q_back, q if q[0] >= 0 else -q, atol=2e-15)


@pytest.mark.parametrize("axis", [np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, 1.0]),
                                  np.array([1.0, -2.0, 0.5]) / math.sqrt(5.25)])
@pytest.mark.parametrize("angle", [math.pi, math.pi - 1e-9, 1e-12, 0.0])
def test_shepperd_is_robust_near_half_turns_and_identity(axis, angle):
    q = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])
    c = F.matrix_from_quaternion(q)
    q_back = F.quaternion_from_matrix(c)
    assert np.all(np.isfinite(q_back))
    np.testing.assert_allclose(F.matrix_from_quaternion(q_back), c, atol=1e-15)
    np.testing.assert_allclose(q_back, q, atol=1e-15)


def test_quaternion_multiply_composes_rotations():
    for p, q in zip(_random_quaternions(20), _random_quaternions(20)):
        np.testing.assert_allclose(
            F.matrix_from_quaternion(F.quaternion_multiply(p, q)),
            F.matrix_from_quaternion(p) @ F.matrix_from_quaternion(q), atol=1e-14)
        np.testing.assert_allclose(
            F.matrix_from_quaternion(F.quaternion_conjugate(q)), F.matrix_from_quaternion(q).T, atol=1e-14)


def test_quaternion_normalize():
    q = np.array([2.0, 0.0, -2.0, 1.0])
    n = F.quaternion_normalize(q)
    np.testing.assert_allclose(n, q / 3.0, atol=1e-16)
    assert q[0] == 2.0  # input untouched


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def test_quaternion_derivative_gives_body_rate_kinematics():
    """d/dt C_I_B = C_I_B [omega_B x] for q_dot = 0.5 q (x) [0, omega_B]."""
    h = 1e-6
    for q, w in zip(_random_quaternions(20), RNG.normal(size=(20, 3))):
        q_dot = F.quaternion_derivative(q, w)
        assert abs(q @ q_dot) < 1e-15  # keeps |q| = 1
        c_dot = (F.matrix_from_quaternion(q + h * q_dot) - F.matrix_from_quaternion(q - h * q_dot)) / (2 * h)
        np.testing.assert_allclose(c_dot, F.matrix_from_quaternion(q) @ _skew(w), atol=1e-8)


def test_quaternion_derivative_equals_thesis_eq_3_32_with_conjugate_scalar_last_ordering():
    for q, w in zip(_random_quaternions(20), RNG.normal(size=(20, 3))):
        q1, q2, q3, q4 = -q[1], -q[2], -q[3], q[0]
        thesis = 0.5 * np.array([[-q4, -q3, q2], [q3, -q4, -q1], [-q2, q1, -q4], [q1, q2, q3]]) @ w
        ours = F.quaternion_derivative(q, w)
        np.testing.assert_allclose(thesis, [-ours[1], -ours[2], -ours[3], ours[0]], atol=1e-15)
