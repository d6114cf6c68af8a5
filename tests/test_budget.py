"""The delta-V budget rates (thesis eqs 8.3-8.8): hand-worked cases and the exact speed identities."""

import math

import numpy as np
import pytest

from nasp_drake.model import budget as B
from nasp_drake.model.environment.earth import G0, OMEGA_EARTH
from nasp_drake.model.vehicle import model as M
from synthetic import synthetic_vehicle

DEG = math.pi / 180


def _pole_state(speed, alpha, mass=80000.0):
    """At the north pole (omega x r = 0), body = inertial axes, ground velocity at alpha below body x."""
    x = np.zeros(M.X_SIZE)
    x[M.X_POSITION + 2] = 6.4e6
    x[M.X_VELOCITY:M.X_VELOCITY + 3] = speed * np.array([math.cos(alpha), 0.0, math.sin(alpha)])
    x[M.X_QUAT] = 1.0
    x[M.X_MASS] = mass
    return x


def test_hand_worked_terms_at_the_pole():
    alpha, eps, thrust, drag, lift, g, mass = 5 * DEG, 12 * DEG, 6.0e5, 1.5e5, 4.0e5, 9.5, 80000.0
    x = _pole_state(3000.0, alpha, mass)
    loads = np.zeros(M.L_SIZE)
    loads[M.L_THRUST] = thrust
    loads[M.L_F_THRUST:M.L_F_THRUST + 3] = thrust * np.array([math.cos(eps), 0.0, -math.sin(eps)])
    u = np.array([math.cos(alpha), 0.0, math.sin(alpha)])
    n = np.array([math.sin(alpha), 0.0, -math.cos(alpha)])  # lift: normal to the air velocity, upward in body
    loads[M.L_F_AERO:M.L_F_AERO + 3] = -drag * u + lift * n
    env = np.zeros(M.E_SIZE)
    env[M.E_GRAVITY + 2] = -g
    out = np.empty(B.B_SIZE)
    B.budget_rates(x, env, loads, OMEGA_EARTH, out)
    assert out[B.B_IDEAL] == pytest.approx(thrust / mass, rel=1e-14)
    assert out[B.B_THRUST_LOSS] == pytest.approx(thrust / mass * (1 - math.cos(alpha + eps)), rel=1e-12)
    assert out[B.B_THRUST_LOSS_PRINTED] == pytest.approx(thrust / mass * math.sin(alpha + eps), rel=1e-12)
    assert out[B.B_DRAG] == pytest.approx(drag / mass, rel=1e-12)
    assert out[B.B_GRAVITY] == pytest.approx(g * math.sin(alpha), rel=1e-12)
    assert out[B.B_GRAVITY_PRINTED] == pytest.approx(G0 * math.sin(alpha), rel=1e-12)
    assert out[B.B_ROTATION] == pytest.approx(0.0, abs=1e-15)  # on the axis the centrifugal term vanishes
    # at the pole the ground and inertial velocities coincide
    assert out[B.B_DRAG_INERTIAL] == pytest.approx(out[B.B_DRAG], rel=1e-12)
    assert out[B.B_THRUST_LOSS_INERTIAL] == pytest.approx(out[B.B_THRUST_LOSS], rel=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_rates_sum_to_the_speed_derivatives(seed):
    """ideal - thrust - drag - gravity + rotation = d|v_G|/dt, and the inertial terms = d|v_I|/dt, exactly."""
    rng = np.random.default_rng(seed)
    vehicle = synthetic_vehicle()
    params = vehicle.params(0.0)
    r = rng.normal(size=3)
    r *= (6.371e6 + rng.uniform(1e3, 6e4)) / np.linalg.norm(r)
    v = rng.normal(size=3) * 2000.0
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    x = np.concatenate([r, v, q, rng.normal(size=3) * 0.01, [90000.0]])
    u = np.zeros(M.U_SIZE)
    u[M.U_EQUIVALENCE_RATIO] = 1.0
    u[M.U_THRUST_ELEVATION] = 10 * DEG
    env, loads, xdot = np.empty(M.E_SIZE), np.empty(M.L_SIZE), np.empty(M.X_SIZE)
    M.environment_kernel(x, params, env)
    from nasp_drake.model.vehicle.bundle import new_aero_point
    M.plant_derivatives(x, u, env, params, vehicle.bundle, new_aero_point(), loads, xdot)
    assert loads[M.L_THRUST] > 0
    out = np.empty(B.B_SIZE)
    w = params[M.P_OMEGA_EARTH]
    B.budget_rates(x, env, loads, w, out)
    omega = np.array([0.0, 0.0, w])
    v_g = v - np.cross(omega, r)
    a_i = xdot[M.X_VELOCITY:M.X_VELOCITY + 3]
    dvg_dt = v_g @ (a_i - np.cross(omega, v)) / np.linalg.norm(v_g)
    dvi_dt = v @ a_i / np.linalg.norm(v)
    ground = out[B.B_IDEAL] - out[B.B_THRUST_LOSS] - out[B.B_DRAG] - out[B.B_GRAVITY] + out[B.B_ROTATION]
    inertial = out[B.B_IDEAL] - out[B.B_THRUST_LOSS_INERTIAL] - out[B.B_DRAG_INERTIAL] - out[B.B_GRAVITY_INERTIAL]
    scale = out[B.B_IDEAL] + abs(out[B.B_DRAG]) + abs(out[B.B_GRAVITY])
    assert ground == pytest.approx(dvg_dt, abs=1e-12 * scale)
    assert inertial == pytest.approx(dvi_dt, abs=1e-12 * scale)
    assert out[B.B_THRUST_LOSS] >= 0.0 and out[B.B_THRUST_LOSS_INERTIAL] >= 0.0


def test_summary_closes_on_an_exact_budget():
    """A budget whose integrals are consistent with the end speeds closes to zero, in both frames."""
    x0 = _pole_state(170.0, 0.0)
    xf = _pole_state(7500.0, 0.0)
    b = np.zeros(B.B_SIZE)
    b[B.B_IDEAL], b[B.B_DRAG], b[B.B_GRAVITY], b[B.B_THRUST_LOSS] = 11000.0, 3000.0, 500.0, 170.0
    b[B.B_DRAG_INERTIAL], b[B.B_GRAVITY_INERTIAL], b[B.B_THRUST_LOSS_INERTIAL] = 3000.0, 500.0, 170.0
    s = B.budget_summary(b, x0, xf, OMEGA_EARTH, circularisation_delta_v=100.0,
                         velocity_after_circularisation=[7600.0, 0.0, 0.0])
    assert s["closure_inertial_rel"] == pytest.approx(0.0, abs=1e-12)
    assert s["closure_ground_rel"] == pytest.approx(0.0, abs=1e-12)
    assert s["final_inertial_speed_ms"] == pytest.approx(7600.0)


def _example_run(path, duration_s, trajectory=False):
    from nasp_drake.gnc.decision import Decision
    from nasp_drake.simulation.scenario import AscentScenario
    from nasp_drake.simulation.runner import simulate

    decision = Decision.from_json("examples/decision_t0_0_reaches_orbit.json")
    return simulate(AscentScenario(duration_s=duration_s), decision, path=path, trajectory=trajectory)


def test_both_paths_integrate_the_same_budget_and_it_closes():
    """30 s of the example ascent on the TM data: the Drake path's budget Integrator states equal the fast
    path's stage-weighted integrals, and ideal - losses + rotation + initial = the final speed."""
    fast = _example_run("fast", 30.0, trajectory=True)
    drake = _example_run("drake", 30.0)
    names = list(B.BUDGET_NAMES)
    a = np.array([fast.delta_v_budget[n] for n in names])
    b = np.array([drake.delta_v_budget[n] for n in names])
    np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(drake.final_state, fast.final_state)
    s = fast.delta_v_budget
    assert s["dv_ideal_ms"] > 50.0  # the engine gave speed in 30 s
    # RK4-consistent integrals: the budget closes to the integrator's accuracy, far below the 0.5 % asked
    assert abs(s["closure_ground_rel"]) < 1e-6
    assert abs(s["closure_inertial_rel"]) < 1e-6
    assert s["dv_initial_ground_ms"] == pytest.approx(170.0, rel=1e-9)  # Table 5.12
    # the trajectory carries the running budget; its last row is the final budget
    assert fast.trajectory["dv_ideal_ms"].iloc[-1] == pytest.approx(s["dv_ideal_ms"], rel=1e-12)
    assert fast.trajectory["dv_ideal_ms"].is_monotonic_increasing


@pytest.mark.slow
def test_budget_of_the_example_ascent_closes_after_circularisation():
    r = _example_run("fast", 4000.0)
    assert r.termination_reason == "target_altitude_reached"
    s = r.delta_v_budget
    assert abs(s["closure_ground_rel"]) < 5e-3 and abs(s["closure_inertial_rel"]) < 5e-3
    assert s["dv_circularisation_ms"] != 0.0
    assert s["final_inertial_speed_ms"] == pytest.approx(7836.0, abs=5.0)  # circular at 120 km after the burn
