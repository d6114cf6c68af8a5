"""The plant, the Diagram and our fixed-step RK4 simulator against conservation laws and Drake's integrator.

Synthetic vehicle data (tests/synthetic.py): these checks are about the equations of motion and
the integrator, not about the TM data.
"""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

from nasp_drake.model.environment.earth import J2_EARTH, MU_EARTH, R_EARTH_MEAN, R_J2_REFERENCE
from nasp_drake.model.environment.gravity import gravity_potential
from nasp_drake.model.flight_state import InitialConditions, initial_state
from nasp_drake.model.orbit import cartesian_to_kepler_array, kepler_to_cartesian_kernel, KEP_RAAN
from nasp_drake.simulation import fast
from nasp_drake.simulation.builders import build_open_loop_diagram
from nasp_drake.simulation.rk4 import FixedStepRK4Simulator
from nasp_drake.outcome.termination import termination_limits
from nasp_drake.model.vehicle import model as M
from nasp_drake.model.vehicle.bundle import new_aero_point
from synthetic import synthetic_vehicle

VEHICLE = synthetic_vehicle()
PARAMS = VEHICLE.params(0.0)
NEUTRAL = np.zeros(M.U_SIZE)
NO_LIMITS = termination_limits(altitude_min_m=-np.inf, altitude_max_m=np.inf, mass_min_kg=0.0,
                               duration_max_s=np.inf, alpha_min_rad=-np.inf, alpha_max_rad=np.inf)


def orbit_state(altitude, inclination_deg=45.0, rates=(0.0, 0.0, 0.0), mass=60000.0):
    r, v = kepler_to_cartesian_kernel(R_EARTH_MEAN + altitude, 0.0, math.radians(inclination_deg), 0.3, 0.0, 0.0, MU_EARTH)
    return np.concatenate([r, v, [1.0, 0.0, 0.0, 0.0], rates, [mass]])


def propagate(x0, duration, dt=0.1, u=NEUTRAL, log_every=1):
    code, steps, x, log = fast.propagate_open_loop(x0, u, dt, int(round(duration / dt)), PARAMS, VEHICLE.bundle, NO_LIMITS,
                                                   log_every)
    return x, log


def non_conservative_acceleration(x):
    env, loads = np.empty(M.E_SIZE), np.empty(M.L_SIZE)
    M.environment_kernel(x, PARAMS, env)
    M.vehicle_loads(x, NEUTRAL, env, PARAMS, VEHICLE.bundle, new_aero_point(), loads)
    from nasp_drake.model.frames import matrix_from_quaternion
    f_b = loads[M.L_F_AERO:M.L_F_AERO + 3] + loads[M.L_F_THRUST:M.L_F_THRUST + 3]
    return matrix_from_quaternion(x[6:10]) @ f_b / x[M.X_MASS]


def test_coast_conserves_energy_and_polar_angular_momentum_to_rk4_level():
    """400 km coast: E = v^2/2 - U and h_z change only by the (tiny) work and torque of the drag."""
    x0 = orbit_state(400e3)
    _, log = propagate(x0, 1000.0)
    t, xs = log[:, 0], log[:, 1:]
    energy = 0.5 * np.sum(xs[:, 3:6] ** 2, axis=1) - gravity_potential(xs[:, 0:3])
    hz = xs[:, 0] * xs[:, 4] - xs[:, 1] * xs[:, 3]
    a_nc = np.array([non_conservative_acceleration(x) for x in xs])
    power = np.sum(a_nc * xs[:, 3:6], axis=1)
    torque_z = xs[:, 0] * a_nc[:, 1] - xs[:, 1] * a_nc[:, 0]
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    impulse_z = np.concatenate([[0.0], np.cumsum(0.5 * (torque_z[1:] + torque_z[:-1]) * np.diff(t))])
    assert work[-1] < 0.0  # drag does negative work, even at 400 km
    assert np.max(np.abs(energy - energy[0] - work)) / abs(energy[0]) < 1e-11
    assert np.max(np.abs(hz - hz[0] - impulse_z)) / abs(hz[0]) < 1e-11


def test_j2_nodal_regression_matches_the_analytic_rate():
    """dRAAN/dt = -3/2 n J2 (R/a)^2 cos i (circular orbit), fitted over two orbits with the 2u short-period terms."""
    altitude, inc = 400e3, 45.0
    x0 = orbit_state(altitude, inc)
    a = R_EARTH_MEAN + altitude
    period = 2 * math.pi * math.sqrt(a**3 / MU_EARTH)
    _, log = propagate(x0, 2 * period, dt=0.5, log_every=20)
    t = log[:, 0]
    raan = np.unwrap([cartesian_to_kepler_array(x[0:3], x[3:6])[KEP_RAAN] for x in log[:, 1:]])
    u = 2 * math.pi * t / period
    design = np.column_stack([np.ones_like(t), t, np.sin(2 * u), np.cos(2 * u)])
    rate = np.linalg.lstsq(design, raan, rcond=None)[0][1]
    n = math.sqrt(MU_EARTH / a**3)
    analytic = -1.5 * n * J2_EARTH * (R_J2_REFERENCE / a) ** 2 * math.cos(math.radians(inc))
    assert rate == pytest.approx(analytic, rel=0.01)


def test_halving_the_step_divides_the_error_by_about_16():
    x0 = orbit_state(400e3)
    ref, _ = propagate(x0, 2400.0, dt=2.5)
    errors = []
    for dt in (40.0, 20.0, 10.0):
        x, _ = propagate(x0, 2400.0, dt=dt)
        errors.append(np.linalg.norm(x[0:3] - ref[0:3]))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    for ratio in ratios:
        assert 13.0 < ratio < 19.0


def test_drake_path_simulator_has_fourth_order_too():
    x0 = orbit_state(400e3)
    finals = {}
    for dt in (40.0, 20.0, 10.0, 2.5):
        d = build_open_loop_diagram(VEHICLE, PARAMS, NEUTRAL, period=dt)
        sim = FixedStepRK4Simulator(d.diagram, d.create_context(x0), dt=dt, update_period=dt)
        finals[dt] = sim.run(2400.0).state
    e = [np.linalg.norm(finals[dt][0:3] - finals[2.5][0:3]) for dt in (40.0, 20.0, 10.0)]
    assert 13.0 < e[0] / e[1] < 19.0 and 13.0 < e[1] / e[2] < 19.0


def test_our_rk4_agrees_with_drakes_runge_kutta5_over_1000_s():
    x0 = orbit_state(400e3, rates=(0.001, -0.002, 0.0005))
    d = build_open_loop_diagram(VEHICLE, PARAMS, NEUTRAL)
    ours = FixedStepRK4Simulator(d.diagram, d.create_context(x0), dt=0.1).run(1000.0).state
    d2 = build_open_loop_diagram(VEHICLE, PARAMS, NEUTRAL)
    simulator = Simulator(d2.diagram, d2.create_context(x0))
    integrator = ResetIntegratorFromFlags(simulator, "runge_kutta5", 0.1)
    integrator.set_fixed_step_mode(True)
    simulator.Initialize()
    simulator.AdvanceTo(1000.0)
    theirs = simulator.get_context().get_continuous_state_vector().CopyToVector()
    assert np.linalg.norm(ours[0:3] - theirs[0:3]) / np.linalg.norm(theirs[0:3]) < 1e-6
    assert np.linalg.norm(ours[3:6] - theirs[3:6]) / np.linalg.norm(theirs[3:6]) < 1e-6
    assert np.max(np.abs(ours[6:10] - theirs[6:10])) < 1e-6


def test_torque_free_tumbling_conserves_angular_momentum_and_rotational_energy():
    """At 900 km the air is too thin to torque the vehicle; the rates are far from a principal axis."""
    x0 = orbit_state(900e3, rates=(0.1, 0.05, -0.08))
    _, log = propagate(x0, 200.0, dt=0.1, log_every=100)
    from nasp_drake.model.frames import matrix_from_quaternion
    from nasp_drake.model.vehicle.tables import mass_lookup
    inertia = mass_lookup(VEHICLE.mass_table, 60000.0)[1:]
    h = np.array([matrix_from_quaternion(x[6:10]) @ (inertia * x[10:13]) for x in log[:, 1:]])
    energy = np.array([0.5 * np.sum(inertia * x[10:13] ** 2) for x in log[:, 1:]])
    assert np.max(np.linalg.norm(h - h[0], axis=1)) / np.linalg.norm(h[0]) < 1e-8
    assert np.max(np.abs(energy - energy[0])) / energy[0] < 1e-8
    # the motion is a real tumble: the body rates change a lot
    assert np.linalg.norm(log[-1, 11:14] - log[0, 11:14]) > 0.01


def test_fast_path_equals_the_drake_path():
    """Same kernels, same order: coast and take-off glide agree to round-off."""
    for x0, duration in ((orbit_state(400e3, rates=(0.001, 0.0, 0.0)), 300.0), (None, 20.0)):
        if x0 is None:
            s = initial_state(InitialConditions())
            x0 = np.concatenate([s.position_I, s.velocity_I, s.quaternion_I_B, s.body_rate_B, [136079.0]])
        u = NEUTRAL.copy()
        u[M.U_ELEVON_LEFT] = u[M.U_ELEVON_RIGHT] = math.radians(-2.0)
        d = build_open_loop_diagram(VEHICLE, PARAMS, u)
        drake_x = FixedStepRK4Simulator(d.diagram, d.create_context(x0), dt=0.1).run(duration).state
        fast_x, _ = propagate(x0, duration, dt=0.1, u=u)
        scale = np.maximum(np.abs(drake_x), 1.0)
        assert np.max(np.abs(fast_x - drake_x) / scale) < 1e-9


def test_glide_from_take_off_has_lift_up_and_drag_back():
    s = initial_state(InitialConditions())
    x0 = np.concatenate([s.position_I, s.velocity_I, s.quaternion_I_B, s.body_rate_B, [136079.0]])
    d = build_open_loop_diagram(VEHICLE, PARAMS, NEUTRAL)
    ctx = d.create_context(x0)
    sim = FixedStepRK4Simulator(d.diagram, ctx, dt=0.1, limits=termination_limits(), probe=d.probe)
    sim.step(0)
    loads = d.plant.GetOutputPort("loads").Eval(d.plant.GetMyContextFromRoot(ctx))
    alpha = loads[M.L_ALPHA]
    f = loads[M.L_F_AERO:M.L_F_AERO + 3]
    # rotate body force into the aerodynamic frame: drag = -x_A, lift = -z_A
    ca, sa = math.cos(alpha), math.sin(alpha)
    drag = -(ca * f[0] + sa * f[2])
    lift = -(-sa * f[0] + ca * f[2])
    q = loads[M.L_DYNAMIC_PRESSURE]
    assert q == pytest.approx(0.5 * 1.225 * 170.0**2, rel=0.02)
    assert drag > 0 and lift > 0
    assert lift / (q * 334.73) == pytest.approx(loads[M.L_COEFF + 2], rel=1e-6)
    assert drag / (q * 334.73) == pytest.approx(loads[M.L_COEFF + 0], rel=1e-6)


def test_first_rk4_stage_reuses_the_evaluation_at_its_state_bit_for_bit():
    """The fast path's first RK4 stage takes the environment and air data of an evaluation at the same state with
    other actuators (model.plant_derivatives_at_air_data): the same derivative and loads as a fresh evaluation."""
    x = orbit_state(30000.0, rates=(0.01, -0.02, 0.005))
    x[M.X_VELOCITY:M.X_VELOCITY + 3] *= 0.3  # in the atmosphere, with air data
    u_old, u_new = NEUTRAL.copy(), NEUTRAL.copy()
    u_old[M.U_EQUIVALENCE_RATIO], u_new[M.U_EQUIVALENCE_RATIO] = 0.5, 0.7
    u_new[M.U_ELEVON_LEFT], u_new[M.U_RUDDER], u_new[M.U_THRUST_ELEVATION] = 0.02, -0.01, 0.03
    env, loads, point, reused = np.empty(M.E_SIZE), np.empty(M.L_SIZE), new_aero_point(), np.empty(M.X_SIZE)
    fast.evaluate_at(x, u_old, PARAMS, VEHICLE.bundle, env, point, loads)
    M.plant_derivatives_at_air_data(x, u_new, env, PARAMS, VEHICLE.bundle, point, loads, reused)
    env2, loads2, fresh = np.empty(M.E_SIZE), np.empty(M.L_SIZE), np.empty(M.X_SIZE)
    M.environment_kernel(x, PARAMS, env2)
    M.plant_derivatives(x, u_new, env2, PARAMS, VEHICLE.bundle, new_aero_point(), loads2, fresh)
    assert np.array_equal(reused, fresh) and np.array_equal(loads, loads2) and np.array_equal(env, env2)
