"""Flight condition from the inertial state and the initial state of Tables 5.12-5.13."""

import dataclasses
import math

import numpy as np
import pytest
from numba import njit

from nasp_drake.model import flight_state as S
from nasp_drake.model import frames as F
from nasp_drake.model import orbit as O
from nasp_drake.model.environment.earth import OMEGA_EARTH, R_EARTH_MEAN

RNG = np.random.default_rng(5122022)


def _angle_error(a, b):
    return abs(math.remainder(a - b, 2.0 * math.pi))


def _build(radius, lon, lat, speed, gam, chi, alp, bet, ban, theta, omega=OMEGA_EARTH):
    return S.initial_state_kernel(radius, lon, lat, speed, gam, chi, alp, bet, ban, theta, omega)


def test_layout_constants_match_named_tuple():
    names = [n for n in dir(S) if n.startswith("FS_") and n != "FS_SIZE"]
    assert len(names) == S.FS_SIZE == len(S.FlightState._fields)
    for field_index, field in enumerate(S.FlightState._fields):
        assert getattr(S, "FS_" + field.upper()) == field_index


def test_round_trip_angles_state_angles():
    n = 300
    cases = np.column_stack([
        R_EARTH_MEAN + RNG.uniform(0.0, 200e3, n),  # radius
        RNG.uniform(0.0, 2 * math.pi, n),  # longitude
        RNG.uniform(-1.3, 1.3, n),  # latitude
        RNG.uniform(50.0, 8000.0, n),  # ground speed
        RNG.uniform(-1.3, 1.3, n),  # flight-path angle
        RNG.uniform(-math.pi, math.pi, n),  # heading
        RNG.uniform(-1.3, 1.3, n),  # angle of attack
        RNG.uniform(-1.3, 1.3, n),  # sideslip
        RNG.uniform(-math.pi, math.pi, n),  # bank
        RNG.uniform(-20.0, 20.0, n),  # Earth rotation angle (t0 of several days)
    ])
    for radius, lon, lat, speed, gam, chi, alp, bet, ban, theta in cases:
        r_I, v_I, q, _ = _build(radius, lon, lat, speed, gam, chi, alp, bet, ban, theta)
        fs = S.flight_state(r_I, v_I, q, theta)
        assert abs(fs.altitude - (radius - R_EARTH_MEAN)) < 1e-6
        assert abs(fs.radius - radius) < 1e-6
        assert abs(fs.ground_speed - speed) < 1e-10
        for got, want in [
            (fs.longitude, lon), (fs.latitude, lat), (fs.flight_path_angle, gam), (fs.heading, chi),
            (fs.angle_of_attack, alp), (fs.sideslip, bet), (fs.bank, ban),
        ]:
            assert _angle_error(got, want) < 1e-10, (got, want)
        assert 0.0 <= fs.longitude < 2 * math.pi
        assert abs(np.linalg.norm(v_I) - fs.inertial_speed) < 1e-12
        # the attitude rebuilt from the angles is the state's attitude
        np.testing.assert_allclose(S.C_I_B_from_flight_state(fs, theta), F.matrix_from_quaternion(q), atol=1e-12)


def test_kernel_and_wrapper_agree():
    r_I, v_I, q, _ = _build(R_EARTH_MEAN + 3e4, 1.0, 0.2, 900.0, 0.1, 0.7, 0.05, 0.01, 0.3, 0.6)
    out = np.full(S.FS_SIZE, np.nan)
    S.flight_state_kernel(r_I, v_I, q, 0.6, OMEGA_EARTH, out)
    np.testing.assert_array_equal(out, np.array(S.flight_state(r_I, v_I, q, 0.6)))
    assert out[S.FS_VELOCITY_DOWN] == pytest.approx(-900.0 * math.sin(0.1), rel=1e-12)


@njit
def _reference_flight_state(r_I, v_I, q, rotation_angle, omega, out):
    """flight_state_kernel composed of the frames.py array functions: the oracle it must match bit for bit."""
    c_r_i = F.C_R_I(rotation_angle)
    radius, longitude, latitude = S.spherical_position(F.mat3_vec(c_r_i, r_I))
    c_v_r = F.C_V_R(longitude, latitude)
    v_V = F.mat3_vec(c_v_r, S.ground_velocity_R(r_I, v_I, rotation_angle, omega))
    ground_speed, gamma, chi = S.speed_flight_path_heading(v_V)
    c_tg_i = F.mat3_mul(F.C_TG_V(gamma, chi), F.mat3_mul(c_v_r, c_r_i))
    alpha, beta, bank = S.aerodynamic_angles_from_C_TG_B(F.mat3_mul(c_tg_i, F.matrix_from_quaternion(q)))
    values = (radius - R_EARTH_MEAN, radius, latitude, longitude, ground_speed,
              math.sqrt(v_I[0] * v_I[0] + v_I[1] * v_I[1] + v_I[2] * v_I[2]), gamma, chi, alpha, beta, bank,
              v_V[0], v_V[1], v_V[2])
    slots = (S.FS_ALTITUDE, S.FS_RADIUS, S.FS_LATITUDE, S.FS_LONGITUDE, S.FS_GROUND_SPEED, S.FS_INERTIAL_SPEED,
             S.FS_FLIGHT_PATH_ANGLE, S.FS_HEADING, S.FS_ANGLE_OF_ATTACK, S.FS_SIDESLIP, S.FS_BANK,
             S.FS_VELOCITY_NORTH, S.FS_VELOCITY_EAST, S.FS_VELOCITY_DOWN)
    for k in range(len(slots)):
        out[slots[k]] = values[k]


def test_allocation_free_kernel_is_bit_identical_to_the_array_composition():
    """flight_state_kernel (register tuples) against the frames.py array functions it replaces, bit for bit."""
    n = 400
    got, ref = np.empty(S.FS_SIZE), np.empty(S.FS_SIZE)
    for k in range(n):
        r = RNG.normal(size=3)
        r *= (R_EARTH_MEAN + RNG.uniform(-1e3, 3e5)) / np.linalg.norm(r)
        v = RNG.normal(size=3) * RNG.uniform(1.0, 8000.0)
        q = RNG.normal(size=4) * (1.0 + 1e-3 * RNG.normal())  # not exactly unit: both normalise
        theta = RNG.uniform(-10.0, 10.0)
        if k == 0:  # on the equator, at rest in the rotating frame, level: zeros and signed zeros
            r, v, q = np.array([R_EARTH_MEAN, 0.0, 0.0]), np.array([0.0, OMEGA_EARTH * R_EARTH_MEAN, 0.0]), np.array([1.0, 0, 0, 0])
            theta = 0.0
        S.flight_state_kernel(r, v, q, theta, OMEGA_EARTH, got)
        _reference_flight_state(r, v, q, theta, OMEGA_EARTH, ref)
        assert np.array_equal(got, ref, equal_nan=True), (k, got - ref)


def test_ground_velocity_removes_earth_rotation():
    # at rest on the equator: inertial velocity is omega R east, ground speed 0
    r_I = np.array([R_EARTH_MEAN, 0.0, 0.0])
    v_I = np.array([0.0, OMEGA_EARTH * R_EARTH_MEAN, 0.0])
    np.testing.assert_allclose(S.ground_velocity_R(r_I, v_I, 0.0), 0.0, atol=1e-12)


def test_heading_90_deg_at_equator_points_east():
    lon = 0.4
    r_I, v_I, _, _ = _build(R_EARTH_MEAN, lon, 0.0, 200.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(v_I / 200.0, [-math.sin(lon), math.cos(lon), 0.0], atol=1e-15)
    np.testing.assert_allclose(r_I / R_EARTH_MEAN, [math.cos(lon), math.sin(lon), 0.0], atol=1e-15)


def test_launch_heading_45_deg_inclination_inertial_vs_ground():
    """45 deg heading at the equator: 45 deg inclination for an inertial velocity, less over ground.

    The Earth's rotation adds omega_E R_E = 465 m/s due east to the ground velocity,
    turning the inertial velocity eastward (inertial heading chi_I > chi_G); at the
    equator cos i = sin chi_I, so the inclination drops: slightly at orbital speed,
    a lot at the 170 m/s take-off speed of Table 5.12.
    """
    v_surface = OMEGA_EARTH * R_EARTH_MEAN
    chi = math.radians(45.0)
    for speed in (170.0, 7836.3):
        r_I, v_I, _, _ = _build(R_EARTH_MEAN, 0.4, 0.0, speed, 0.05, chi, 0.0, 0.0, 0.0, 0.0, 0.0)
        assert O.kepler_elements(r_I, v_I).inclination == pytest.approx(chi, abs=1e-12)

        r_I, v_I, _, _ = _build(R_EARTH_MEAN, 0.4, 0.0, speed, 0.05, chi, 0.0, 0.0, 0.0, 0.0)
        inclination = O.kepler_elements(r_I, v_I).inclination
        horizontal = speed * math.cos(0.05)
        chi_inertial = math.atan2(horizontal * math.sin(chi) + v_surface, horizontal * math.cos(chi))
        assert inclination == pytest.approx(math.pi / 2 - chi_inertial, abs=1e-12)
        assert inclination < chi
    # at orbital speed the loss is a couple of degrees
    assert math.degrees(chi) - math.degrees(inclination) == pytest.approx(2.3, abs=0.2)


def test_ground_heading_for_inclination_eqs_5_15_5_16():
    target = math.radians(45.0)
    v_circ = O.circular_speed(R_EARTH_MEAN + 120e3)
    v_surface = OMEGA_EARTH * R_EARTH_MEAN
    chi_ground = S.ground_heading_for_inclination(target, 0.0, v_circ, v_surface)
    assert math.degrees(chi_ground) == pytest.approx(42.49, abs=0.01)
    # the ground velocity that goes with it, plus the Earth's rotation, is v_circ at 45 deg inertial heading
    ground_speed = math.hypot(v_circ * math.sin(target) - v_surface, v_circ * math.cos(target))
    # (launched from the surface, where the Earth's eastward speed is V_E exactly)
    r_I, v_I, _, _ = _build(R_EARTH_MEAN, 1.0, 0.0, ground_speed, 0.0, chi_ground, 0.0, 0.0, 0.0, 0.0)
    assert O.kepler_elements(r_I, v_I).inclination == pytest.approx(target, abs=1e-12)
    assert np.linalg.norm(v_I) == pytest.approx(v_circ, rel=1e-12)
    # beyond the reachable latitude the heading saturates instead of failing
    assert math.isfinite(S.ground_heading_for_inclination(target, math.radians(50.0), v_circ, v_surface))


def test_raan_moves_with_earth_rotation_angle_only():
    base = S.InitialConditions()
    el0 = O.kepler_elements(*S.initial_state(base)[:2])
    for t0 in (600.0, 3600.0, -7200.0, 86400.0 * 3.3):
        st = S.initial_state(dataclasses.replace(base, launch_time=t0))
        el = O.kepler_elements(st.position_I, st.velocity_I)
        assert _angle_error(el.raan - el0.raan, OMEGA_EARTH * t0) < 1e-10
        assert el.inclination == pytest.approx(el0.inclination, abs=1e-12)
        assert el.eccentricity == pytest.approx(el0.eccentricity, abs=1e-12)
        assert el.semi_major_axis == pytest.approx(el0.semi_major_axis, rel=1e-12)
    # launching northward from the equator: the launch site is the ascending node
    assert _angle_error(el0.raan, base.longitude) < 1e-12
    st = S.initial_state(dataclasses.replace(base, earth_rotation_angle_epoch=F.EARTH_ROTATION_ANGLE_J2000))
    assert math.degrees(O.kepler_elements(st.position_I, st.velocity_I).raan) == pytest.approx(303.9, abs=0.1)


def test_initial_body_rates_equal_earth_rotation_in_body_axes():
    for alp, bet, ban, t0 in [(0.087, 0.0, 0.0, 0.0), (0.2, -0.1, 0.5, 3600.0)]:
        ic = dataclasses.replace(S.InitialConditions(), angle_of_attack=alp, sideslip=bet, bank=ban, launch_time=t0)
        st = S.initial_state(ic)
        c_i_b = F.matrix_from_quaternion(st.quaternion_I_B)
        np.testing.assert_allclose(c_i_b @ st.body_rate_B, [0.0, 0.0, OMEGA_EARTH], rtol=0, atol=1e-18)
        assert np.linalg.norm(st.body_rate_B) == pytest.approx(OMEGA_EARTH, rel=1e-14)
        # Table 5.13: 4.18e-3 deg/s about Z_I
        assert math.degrees(np.linalg.norm(st.body_rate_B)) == pytest.approx(4.18e-3, abs=5e-6)
    assert np.all(S.initial_state(S.InitialConditions(), omega_earth=0.0).body_rate_B == 0.0)


def test_default_initial_conditions_are_tables_5_12_and_5_13():
    ic = S.InitialConditions()
    assert ic.altitude == 0.0 and ic.radius == R_EARTH_MEAN
    assert math.degrees(ic.longitude) == pytest.approx(23.433)
    assert ic.latitude == 0.0
    assert ic.ground_speed == 170.0
    assert math.degrees(ic.flight_path_angle) == pytest.approx(5.0)
    assert 0.0 <= math.degrees(ic.heading) <= 90.0
    assert math.degrees(ic.angle_of_attack) == pytest.approx(5.0)
    assert ic.sideslip == 0.0 and ic.bank == 0.0 and ic.launch_time == 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        ic.bank = 1.0  # type: ignore[misc]

    st = S.initial_state(ic)
    assert st.earth_rotation_angle == 0.0
    fs = S.flight_state(st.position_I, st.velocity_I, st.quaternion_I_B, st.earth_rotation_angle)
    assert fs.altitude == pytest.approx(0.0, abs=1e-6)
    assert fs.ground_speed == pytest.approx(170.0, rel=1e-14)
    assert fs.flight_path_angle == pytest.approx(ic.flight_path_angle, abs=1e-14)
    assert fs.heading == pytest.approx(ic.heading, abs=1e-14)
    assert fs.angle_of_attack == pytest.approx(ic.angle_of_attack, abs=1e-14)
    assert fs.longitude == pytest.approx(ic.longitude, abs=1e-14)
    # the flight state follows the Earth's rotation in time
    t = 100.0
    theta = F.earth_rotation_angle(t, ic.launch_time)
    r_later = F.C_I_R(theta) @ F.C_R_I(0.0) @ st.position_I  # the same ground point, t seconds later
    v_later = np.cross([0.0, 0.0, OMEGA_EARTH], r_later)
    fs_later = S.flight_state(r_later, v_later, st.quaternion_I_B, theta)
    assert fs_later.longitude == pytest.approx(ic.longitude, abs=1e-14)
    assert fs_later.ground_speed == pytest.approx(0.0, abs=1e-9)


def test_wrapper_validates_shapes():
    with pytest.raises(ValueError):
        S.flight_state(np.zeros(2), np.zeros(3), np.array([1.0, 0, 0, 0]), 0.0)
