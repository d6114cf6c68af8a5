"""Guidance, attitude-control and trim laws on hand-worked inputs (thesis chapter 6)."""

import math

import numpy as np
import pytest

from nasp_drake.model.frames import C_A_B, C_TG_AG, C_V_TG
from nasp_drake.gnc import layout as C
from nasp_drake.gnc.attitude import body_rate_command, indi_increment, limit_command, pull_up_max_step
from nasp_drake.gnc.chain import phase_for
from nasp_drake.gnc.guidance import (alpha_indi, bank_ndi, max_speed, throttle_indi, trajectory_rates,
                                     velocity_virtual_control)
from nasp_drake.gnc.trim import trim_increment, tvc_pitch_effectiveness
from nasp_drake.model.vehicle.heating import dynamic_pressure, stagnation_heat_flux
from nasp_drake.model.vehicle.propulsion import thrust_force_moment

DEG = math.pi / 180


def test_speed_limits_of_dynamic_pressure_and_heat_flux():
    # sea level: the dynamic-pressure limit binds, sqrt(2 * 95 kPa / 1.225)
    assert max_speed(1.225, 95e3, 8e6, 0.1) == pytest.approx(math.sqrt(2 * 95e3 / 1.225))
    # thin air: the heat-flux limit binds, and at that speed Chapman gives exactly the limit
    v = max_speed(1e-3, 95e3, 8e6, 0.1)
    assert v < math.sqrt(2 * 95e3 / 1e-3)
    assert stagnation_heat_flux(1e-3, v, 0.1) == pytest.approx(8e6, rel=1e-12)
    assert dynamic_pressure(1.225, max_speed(1.225, 95e3, 8e6, 0.1)) == pytest.approx(95e3)
    assert velocity_virtual_control(100.0, 1000.0, 4.0, 9.2) == 9.2
    assert velocity_virtual_control(1000.0, 999.0, 4.0, 9.2) == pytest.approx(-4.0)


def test_trajectory_rates_of_level_flight_and_turns():
    m, v, r = 1e5, 2000.0, 6.4e6
    g = 9.7
    # lift balancing gravity minus the centripetal relief: no flight-path-angle change (non-rotating Earth)
    f_gamma = m * g - m * v * v / r - m * g
    _, gdot, _ = trajectory_rates(0.0, f_gamma + m * v * v / r - m * v * v / r, 0.0, m, v, 0.0, 0.5, r, 0.0, 0.0)
    assert gdot == pytest.approx(0.0 + v / r + f_gamma / (m * v))
    f_gamma = -m * v * v / r  # net force: gravity minus lift
    _, gdot, _ = trajectory_rates(0.0, f_gamma, 0.0, m, v, 0.0, 0.5, r, 0.0, 0.0)
    assert gdot == pytest.approx(0.0, abs=1e-15)
    # a side force to the right turns the heading at F / (m V cos gamma), at the equator heading east
    _, _, cdot = trajectory_rates(0.0, 0.0, 1e4, m, v, 0.3, 0.5 * math.pi, r, 0.0, 0.0)
    assert cdot == pytest.approx(1e4 / (m * v * math.cos(0.3)))
    vdot, _, _ = trajectory_rates(5e4, 0.0, 0.0, m, v, 0.1, 1.0, r, 0.2, 0.0)
    assert vdot == pytest.approx(0.5)


def test_throttle_indi_reaches_the_virtual_control_on_a_linear_engine():
    q, m, ct_phi, eps, alpha = 5e4, 1.2e5, 300.0, 0.05, 0.03
    g = q / m * ct_phi * (math.cos(eps) * math.cos(alpha) - math.sin(eps) * math.sin(alpha))
    vdot = lambda phi: -2.0 + g * phi  # linear in phi: INDI is exact
    phi0, nu = 0.4, 3.0
    phi = throttle_indi(phi0, nu, vdot(phi0), ct_phi, q, m, eps, alpha, 10.0)
    assert vdot(phi) == pytest.approx(nu, rel=1e-12)
    assert throttle_indi(phi0, 1e3, vdot(phi0), ct_phi, q, m, eps, alpha, 1.2) == 1.2
    assert throttle_indi(phi0, -1e3, vdot(phi0), ct_phi, q, m, eps, alpha, 1.2) == 0.0
    assert throttle_indi(0.7, nu, 0.0, 0.0, q, m, eps, alpha, 1.2) == 0.7  # no effectiveness: keep


def test_alpha_indi_reaches_the_virtual_control_on_a_linear_lift_model():
    q, s, m, v, bank, cl_a = 3e4, 334.73, 1.1e5, 1500.0, 0.2, 2.5
    gain = q * s * cl_a * math.cos(bank) / (m * v)
    gdot = lambda a: -0.01 + gain * (a - 0.02)
    alpha = 0.02
    cmd = alpha_indi(alpha, 0.004, gdot(alpha), cl_a, q, s, m, v, bank, -1 * DEG, 12 * DEG)
    assert gdot(cmd) == pytest.approx(0.004, rel=1e-12)
    assert alpha_indi(alpha, 10.0, gdot(alpha), cl_a, q, s, m, v, bank, -1 * DEG, 12 * DEG) == pytest.approx(12 * DEG)


def test_bank_law_turns_towards_the_commanded_heading_for_either_sign_of_lift():
    args = dict(mass=1e5, speed=2000.0, gamma=0.1, chi=0.7, radius=6.45e6, latitude=0.1, gravity=9.7)
    base = lambda lift, nu_chi, side=0.0: bank_ndi(lift, side, 0.0, args["mass"], args["speed"], args["gamma"],
                                                    args["chi"], args["radius"], args["latitude"], args["gravity"],
                                                    0.0, nu_chi, 0.01)
    # no heading error and no curvature term (chi such that sin(chi) tan(lat) = 0 is not needed: compare to it)
    zero = base(1e6, 0.0)
    right = base(1e6, 0.01)
    assert right > zero  # positive heading error: bank right (positive = right wing down)
    assert base(-1e6, 0.01) < -zero  # negative lift: bank the other way to get the same horizontal force
    # the commanded bank realises the demanded horizontal/vertical force ratio (eqs 6.14-6.16)
    m, v, g, r, gam = args["mass"], args["speed"], args["gravity"], args["radius"], args["gamma"]
    horiz = m * v * math.cos(gam) * 0.01 - m * v * v / r * math.cos(gam) ** 2 * math.tan(0.1) * math.sin(0.7)
    vert = m * g * math.cos(gam) - m * v * v / r * math.cos(gam)
    assert math.tan(right) == pytest.approx(horiz / vert, rel=1e-12)


def _c_b_v(a, b, s, g, c):
    """C_B_V = C_B_A C_AG_TG C_TG_V."""
    return C_A_B(a, b).T @ C_TG_AG(s).T @ C_V_TG(g, c).T


def test_body_rate_kinematics_match_the_rotation_of_c_b_v():
    """omega_B/V from finite differences of C_B_V(alpha, beta, bank, gamma, chi) equals the rate law."""
    angles = np.array([0.1, -0.05, 0.4, 0.3, 1.2])  # alpha, beta, bank, gamma, chi
    rates = np.array([0.02, -0.01, 0.05, 0.003, -0.004])  # their time derivatives
    h = 1e-6
    cp = _c_b_v(*(angles + h * rates))
    cm = _c_b_v(*(angles - h * rates))
    c0 = _c_b_v(*angles)
    cdot = (cp - cm) / (2 * h)
    skew = -cdot @ c0.T  # for a passive C_B_V: d/dt C_B_V = -[omega x] C_B_V
    omega_fd = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
    omega = body_rate_command(rates[2], rates[0], rates[1], angles[0], angles[1], angles[2], angles[3], rates[3],
                              rates[4], np.zeros(3))
    assert np.allclose(omega, omega_fd, atol=1e-9)
    # the simple cases: a bank rate is a roll rate, an alpha rate a pitch rate, a sideslip rate a negative yaw rate
    assert np.allclose(body_rate_command(0.1, 0.2, 0.3, 0, 0, 0, 0, 0, 0, np.zeros(3)), [0.1, 0.2, -0.3])


def test_indi_increment_on_a_linear_moment_model():
    rng = np.random.default_rng(0)
    eff = rng.normal(size=(3, 3)) * 1e6
    inertia = np.array([1e6, 8e6, 8.5e6])
    omegadot0 = np.array([0.01, -0.02, 0.005])
    nu = np.array([0.0, 0.03, -0.01])
    du = indi_increment(eff, inertia, nu, omegadot0)
    assert np.allclose(omegadot0 + (eff @ du) / inertia, nu, atol=1e-12)
    assert np.all(indi_increment(np.zeros((3, 3)), inertia, nu, omegadot0) == 0.0)
    # no roll power: pitch and yaw are still controlled exactly, roll as well as it can be
    eff[0, :] = 0.0
    du = indi_increment(eff, inertia, nu, omegadot0)
    achieved = omegadot0 + (eff @ du) / inertia
    assert np.allclose(achieved[1:], nu[1:], atol=1e-12)


def test_indi_increment_is_numpys_solve_bit_for_bit():
    """The allocation-free increment calls the LAPACK routine np.linalg.solve calls, on the same column-major
    input: the same bits (and pinv's in the singular case)."""
    from numba import njit

    @njit
    def numpy_increment(eff, inertia, nu, omegadot0, singular):  # the arithmetic before issue 11
        b = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                b[i, j] = eff[i, j] / inertia[i]
        if singular:
            return np.linalg.pinv(b, rcond=1e-9) @ (nu - omegadot0)
        return np.linalg.solve(b, nu - omegadot0)

    rng = np.random.default_rng(11)
    inertia = np.array([1.1e6, 8.2e6, 8.5e6])
    for _ in range(200):
        eff = rng.normal(size=(3, 3)) * 10.0 ** rng.uniform(4, 8)
        eff[2, 0:2] = 0.0 if rng.uniform() < 0.5 else eff[2, 0:2]  # the surface matrix's zero pattern, sometimes
        nu, omegadot0 = rng.normal(size=3) * 0.05, rng.normal(size=3) * 0.05
        solved = numpy_increment(eff, inertia, nu, omegadot0, False)
        assert np.array_equal(indi_increment(eff, inertia, nu, omegadot0), solved)
    eff[0, :] = 0.0  # singular: the least-squares branch
    least_squares = numpy_increment(eff, inertia, nu, omegadot0, True)
    assert np.array_equal(indi_increment(eff, inertia, nu, omegadot0), least_squares)
    eff[1, 1] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        indi_increment(eff, inertia, nu, omegadot0)


def test_deflection_limits():
    assert limit_command(0.0, 10 * DEG, 4 * DEG, -20 * DEG, 20 * DEG) == pytest.approx(4 * DEG)
    assert limit_command(18 * DEG, 30 * DEG, 4 * DEG, -20 * DEG, 20 * DEG) == pytest.approx(20 * DEG)
    assert limit_command(0.0, -1 * DEG, 4 * DEG, -20 * DEG, 20 * DEG) == pytest.approx(-1 * DEG)
    assert pull_up_max_step(4 * DEG, 9.5e3, 95e3) == pytest.approx(0.4 * DEG)  # eq 6.43


def test_trim_cancels_the_natural_pitch_acceleration_and_tvc_sign():
    iyy, qdot0, eff = 8e6, 0.02, -3e7
    du = trim_increment(qdot0, iyy, eff)
    assert qdot0 + eff * du / iyy == pytest.approx(0.0, abs=1e-15)
    assert trim_increment(qdot0, iyy, 0.0) == 0.0
    # the TVC effectiveness is the derivative of the thrust moment (eq 6.39 without the small-angle step)
    f, m1, m2 = np.zeros(3), np.zeros(3), np.zeros(3)
    thrust, eps, x_cg, cot, h = 1e6, 0.1, 3.0, 19.1, 1e-6
    thrust_force_moment(thrust, eps + h, x_cg, cot, f, m1)
    thrust_force_moment(thrust, eps - h, x_cg, cot, f, m2)
    assert (m1[1] - m2[1]) / (2 * h) == pytest.approx(tvc_pitch_effectiveness(thrust, eps, x_cg, cot), rel=1e-7)
    assert tvc_pitch_effectiveness(thrust, 0.0, x_cg, cot) < 0  # thrust tilted up pitches the nose down


def test_phases_switch_at_the_pull_up_and_cut_off_altitudes_and_latch():
    g = np.zeros(C.G_SIZE)
    g[C.G_H_PULL_UP], g[C.G_H_CUTOFF] = 48e3, 70e3
    v = 7000.0
    for law in (C.LAW_THESIS, C.LAW_ROBUST):
        g[C.G_CONTROL_LAW] = law
        g[C.G_PULL_UP_SPEED_MIN] = 6500.0
        assert phase_for(C.PHASE_ASCENT, 10e3, g, v) == C.PHASE_ASCENT
        assert phase_for(C.PHASE_ASCENT, 48e3, g, v) == C.PHASE_PULL_UP
        assert phase_for(C.PHASE_PULL_UP, 47e3, g, v) == C.PHASE_PULL_UP  # latched: no way back
        assert phase_for(C.PHASE_PULL_UP, 70.5e3, g, v) == C.PHASE_COAST
        assert phase_for(C.PHASE_COAST, 60e3, g, v) == C.PHASE_COAST
        # the robust law's minimum pull-up speed (thesis ch. 9): the pull-up waits, the cut-off does not
        g[C.G_PULL_UP_SPEED_MIN] = 7500.0
        expected = C.PHASE_ASCENT if law == C.LAW_ROBUST else C.PHASE_PULL_UP
        assert phase_for(C.PHASE_ASCENT, 49e3, g, v) == expected
        assert phase_for(C.PHASE_ASCENT, 49e3, g, 7600.0) == C.PHASE_PULL_UP
        assert phase_for(C.PHASE_ASCENT, 70.5e3, g, v) == C.PHASE_COAST
