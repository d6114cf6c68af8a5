"""Vehicle kernels on hand-worked cases with synthetic tables (the physics, not the TM data)."""

import numpy as np
import pytest

from nasp_drake.model.environment.earth import G0
from nasp_drake.model.vehicle import aerodynamics as A
from nasp_drake.model.vehicle import heating as H
from nasp_drake.model.vehicle import propulsion as P
from nasp_drake.model.vehicle.bundle import build_bundle, new_aero_point
from nasp_drake.model.vehicle.tables import GridTable, TableBank
from synthetic import synthetic_tables

DEG = np.pi / 180


MASS = np.array([[59968.0, 4.0, 1.0e6, 8.0e6, 8.3e6], [136079.0, 3.0, 1.6e6, 1.2e7, 1.25e7]])


def synthetic_bank():
    """The shared synthetic tables (tests/synthetic.py): odd/even in deflection, left = mirrored right."""
    return TableBank.from_tables(synthetic_tables())


@pytest.fixture(scope="module")
def bank():
    return synthetic_bank()


def coeffs(bank, mach, alpha, beta=0.0, el=0.0, er=0.0, ru=0.0, ca=0.0, p=0.0, q=0.0, r=0.0):
    out = np.zeros(6)
    A.aero_coefficients(build_bundle(bank, MASS), new_aero_point(), mach, alpha, beta, el, er, ru, ca, p, q, r, out)
    return out


def test_zero_deflection_gives_the_basic_vehicle(bank):
    c = coeffs(bank, 2.0, 2 * DEG)
    assert c[A.COEFF_DRAG] == pytest.approx(0.02 + 0.5 * (2 * DEG) ** 2, abs=1e-14)
    assert c[A.COEFF_LIFT] == pytest.approx(0.05 + 2.0 * 2 * DEG, abs=1e-14)
    assert c[A.COEFF_PITCH] == pytest.approx(0.01 - 0.3 * 2 * DEG, abs=1e-14)
    assert c[A.COEFF_SIDE_FORCE] == 0.0 and c[A.COEFF_ROLL] == 0.0 and c[A.COEFF_YAW] == 0.0


def test_symmetric_elevons_give_no_rolling_moment_and_antisymmetric_ones_no_lift_change(bank):
    sym = coeffs(bank, 4.0, 3 * DEG, el=7 * DEG, er=7 * DEG)
    assert sym[A.COEFF_ROLL] == pytest.approx(0.0, abs=1e-15)
    assert sym[A.COEFF_YAW] == pytest.approx(0.0, abs=1e-15)
    assert sym[A.COEFF_SIDE_FORCE] == pytest.approx(0.0, abs=1e-15)
    anti = coeffs(bank, 4.0, 3 * DEG, el=-7 * DEG, er=7 * DEG)
    base = coeffs(bank, 4.0, 3 * DEG)
    assert anti[A.COEFF_LIFT] == pytest.approx(base[A.COEFF_LIFT], abs=1e-14)
    assert anti[A.COEFF_ROLL] != 0.0


def test_canard_only_below_mach_0_9(bank):
    with_canard = coeffs(bank, 0.5, 2 * DEG, ca=10 * DEG)
    without = coeffs(bank, 0.5, 2 * DEG)
    assert with_canard[A.COEFF_PITCH] != pytest.approx(without[A.COEFF_PITCH])
    assert coeffs(bank, 1.2, 2 * DEG, ca=10 * DEG)[A.COEFF_PITCH] == pytest.approx(coeffs(bank, 1.2, 2 * DEG)[A.COEFF_PITCH])


def test_rate_and_sideslip_derivatives_enter_linearly(bank):
    c = coeffs(bank, 2.0, 0.0, beta=0.01, p=0.002, q=0.003, r=-0.001)
    assert c[A.COEFF_SIDE_FORCE] == pytest.approx(-0.5 * 0.01)
    assert c[A.COEFF_ROLL] == pytest.approx(-0.05 * 0.01 - 0.2 * 0.002 + 0.05 * -0.001)
    assert c[A.COEFF_PITCH] == pytest.approx(0.01 - 1.0 * 0.003)
    assert c[A.COEFF_YAW] == pytest.approx(0.1 * 0.01 - 0.02 * 0.002 - 0.3 * -0.001)


def test_forces_in_body_axes_and_moment_transfer():
    cf = np.array([0.1, 0.05, 0.4, 0.0, 0.0, 0.0])
    f, m = np.zeros(3), np.zeros(3)
    A.aero_forces_moments(cf, 1000.0, 0.0, 0.0, 300.0, 18.0, 24.0, 0.0, f, m)
    assert np.allclose(f, [-0.1 * 3e5, 0.05 * 3e5, -0.4 * 3e5])
    assert np.allclose(m, 0.0)
    # at alpha = 90 deg the lift (up in A) points along +x_B and the drag along +z_B
    A.aero_forces_moments(cf, 1000.0, np.pi / 2, 0.0, 300.0, 18.0, 24.0, 0.0, f, m)
    assert np.allclose(f, [0.4 * 3e5, 0.05 * 3e5, -0.1 * 3e5], atol=1e-9)
    # force magnitude is preserved for any alpha, beta
    A.aero_forces_moments(cf, 1000.0, 0.3, -0.2, 300.0, 18.0, 24.0, 0.0, f, m)
    assert np.linalg.norm(f) == pytest.approx(3e5 * np.linalg.norm(cf[:3]))
    # lift at the mrc, c.g. 3 m aft of it: nose-up pitching moment L * 3 m
    A.aero_forces_moments(np.array([0.0, 0.0, 0.4, 0, 0, 0]), 1000.0, 0.0, 0.0, 300.0, 18.0, 24.0, 3.0, f, m)
    assert m[1] == pytest.approx(0.4 * 3e5 * 3.0)


def test_thrust_moment_vanishes_through_the_cg_and_has_the_right_sign():
    f, m = np.zeros(3), np.zeros(3)
    P.thrust_force_moment(1e6, 0.1, 19.1, 19.1, f, m)
    assert np.allclose(m, 0.0)
    assert np.allclose(f, [1e6 * np.cos(0.1), 0.0, -1e6 * np.sin(0.1)])
    # thrust line 16 m behind the c.g. pointing up (negative z): nose-down moment
    P.thrust_force_moment(1e6, 0.1, 3.1, 19.1, f, m)
    assert m[1] == pytest.approx(-16.0 * 1e6 * np.sin(0.1))
    P.thrust_force_moment(1e6, 0.0, 3.1, 19.1, f, m)
    assert np.allclose(m, 0.0)


def test_thrust_and_mass_flow_from_tables():
    mach = np.array([0.0, 5.0, 25.0])
    q = np.array([0.0, 50000.0])
    phi = np.array([0.0, 1.0, 2.0])
    ct = np.einsum("i,j,k->ijk", np.ones(3), np.ones(2), phi) * 10.0  # m^2
    isp = np.full((3, 2, 3), 2000.0)
    engine = {"CT": GridTable("CT", ("mach", "dynamic_pressure", "equivalence_ratio"), [mach, q, phi], ct),
              "Isp": GridTable("Isp", ("mach", "dynamic_pressure", "equivalence_ratio"), [mach, q, phi], isp)}
    bank = TableBank.from_tables({**synthetic_tables(), **engine})
    veh = build_bundle(bank, MASS)
    thrust, mdot = P.engine_thrust_and_mass_flow(veh, new_aero_point(), 6.0, 40000.0, 1.5)
    assert thrust == pytest.approx(15.0 * 40000.0)
    assert mdot == pytest.approx(thrust / (2000.0 * G0))
    assert P.engine_thrust_and_mass_flow(veh, new_aero_point(), 6.0, 40000.0, 0.0)[1] == 0.0
    assert bank.lookup("dCT/dequivalence_ratio", 6.0, 40000.0, 0.7) == pytest.approx(10.0)


def test_chapman_heat_flux_units():
    # 18 / sqrt(0.1) * sqrt(0.01) * 3^3 = 153.7 W/cm^2 = 1.537 MW/m^2 at 3 km/s, rho 0.01, R_N 0.1 m
    assert H.stagnation_heat_flux(0.01, 3000.0, 0.1) == pytest.approx(18 / np.sqrt(0.1) * 0.1 * 27 * 1e4, rel=1e-12)
    assert H.dynamic_pressure(1.225, 100.0) == pytest.approx(6125.0)
    assert H.axial_load_factor(136079.0 * G0, 136079.0) == pytest.approx(1.0)


def test_rcs_moments():
    m = A.rcs_moments(0.001, -0.002, 0.003, 100.0, 334.73, 18.3, 24.4)
    assert np.allclose(m, 100.0 * 334.73 * np.array([18.3 * 0.001, 24.4 * -0.002, 18.3 * 0.003]), rtol=1e-15)
