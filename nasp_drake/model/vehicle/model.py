"""The vehicle plant model as kernels: environment sample, loads, and the 14-state derivative.

The vectors (state x, actuators u, environment e, parameters p, loads) and every slot's name, unit and
meaning are laid out once, in :mod:`nasp_drake.model.vehicle.layout` (``STATE``, ``ACTUATOR``, ...); the
constants are re-exported here, so kernels read ``model.X_MASS``, ``model.L_MACH`` etc.

Derivatives: eq 3.28 (translation, forces rotated to I by C_I_B), eq 3.32 (quaternion
kinematics in the [w, x, y, z] form, full-inertia Euler equations with products of inertia zero
as the TM gives none), mass rate -T / (Isp g0) (eq 4.23). The air is at rest in the rotating
frame: the airspeed is the ground velocity, and the rate derivatives (Cl_p ...) use the body
rate relative to the rotating atmosphere, so a vehicle at rest on the ground feels no damping.
"""

import math

from numba.extending import register_jitable

from ...runtime.jit import entry_kernel, flat_kernel, kernel

from ..environment.atmosphere import ALTITUDE_MAX_M, ALTITUDE_MIN_M, us76_kernel
from ..environment.gravity import gravity_acceleration_xyz
from .aerodynamics import aero_forces_moments_trig, aero_partial_sums, aero_total_coefficients, rcs_moments
from .bundle import (MEMO_P_HAT, MEMO_Q_HAT, MEMO_R_HAT, alpha_beta_trig, elevation_trig, mass_properties,
                     point_locate_air, point_locate_surfaces)
from .heating import axial_load_factor, dynamic_pressure, stagnation_heat_flux
from .propulsion import engine_thrust_and_mass_flow, thrust_force_moment_trig

# the plant's vector layouts (one definition each: layout.py), read by every kernel as model.X_* etc.
from .layout import (  # noqa: F401 - re-exported: the kernels read model.X_SIZE, model.L_MACH, ...
    X_POSITION, X_VELOCITY, X_QUAT, X_RATE, X_MASS, X_SIZE, U_ELEVON_LEFT, U_ELEVON_RIGHT, U_RUDDER, U_CANARD,
    U_EQUIVALENCE_RATIO, U_THRUST_ELEVATION, U_RCS_X, U_RCS_Y, U_RCS_Z, U_SIZE, E_ALTITUDE, E_TEMPERATURE,
    E_PRESSURE, E_DENSITY, E_SPEED_OF_SOUND, E_GRAVITY, E_SIZE, P_S_REF, P_B_REF, P_C_REF, P_COT_AFT_OF_MRC,
    P_NOSE_RADIUS, P_MU, P_J2, P_R_J2, P_OMEGA_EARTH, P_R_EARTH, P_EARTH_ANGLE_AT_T0, P_DENSITY_SCALE, P_SIZE, L_ALPHA, L_BETA,
    L_AIRSPEED, L_MACH, L_DYNAMIC_PRESSURE, L_HEAT_FLUX, L_AXIAL_LOAD, L_THRUST, L_MASS_FLOW, L_X_CG, L_IXX, L_IYY,
    L_IZZ, L_F_AERO, L_M_AERO, L_F_THRUST, L_M_THRUST, L_M_RCS, L_COEFF, L_SIZE, LOAD_NAMES, COEFF_DRAG,
    COEFF_SIDE_FORCE, COEFF_LIFT, COEFF_ROLL, COEFF_PITCH, COEFF_YAW,
)

#: below this airspeed the aerodynamic angles and rate derivatives are not defined
MIN_AIRSPEED = 1.0


@kernel
def environment_kernel(state, params, out):
    """US76 atmosphere and J2 gravity at the vehicle (altitude above the mean sphere, thesis 4.1.1).

    ``params[P_DENSITY_SCALE]`` multiplies density and pressure alike (the temperature, and so the speed of
    sound and the gas law, stay those of US76): an atmosphere denser or thinner than the standard one at every
    altitude. The plant and the G&C read the same environment, as an air-data system measuring the actual
    dynamic pressure would give them; 1 reproduces US76 to the bit.
    """
    x, y, z = state[X_POSITION], state[X_POSITION + 1], state[X_POSITION + 2]
    altitude = math.sqrt(x * x + y * y + z * z) - params[P_R_EARTH]
    # the atmosphere is sampled inside its domain; leaving it is a termination condition
    h = min(max(altitude, ALTITUDE_MIN_M), ALTITUDE_MAX_M)
    t_k, p, rho, a = us76_kernel(h)
    out[E_ALTITUDE] = altitude
    out[E_TEMPERATURE] = t_k
    density_scale = params[P_DENSITY_SCALE]
    out[E_PRESSURE] = p * density_scale
    out[E_DENSITY] = rho * density_scale
    out[E_SPEED_OF_SOUND] = a
    gx, gy, gz = gravity_acceleration_xyz(x, y, z, params[P_MU], params[P_J2], params[P_R_J2])
    out[E_GRAVITY] = gx
    out[E_GRAVITY + 1] = gy
    out[E_GRAVITY + 2] = gz


@register_jitable
def quaternion_matrix(q0, q1, q2, q3):
    """C_I_B entries (row-major 9-tuple) of q = [w, x, y, z], the arithmetic of frames.matrix_from_quaternion."""
    n = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    w = q0 / n
    x = q1 / n
    y = q2 / n
    z = q3 / n
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
            2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
            2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))


@entry_kernel
def aero_point_loads(state, actuators, env, params, veh, point, out, air_data_held):
    """First half of :func:`vehicle_loads`: air data, mass properties, located table point, partial sums.

    Everything that depends on the state and on the elevons and rudder only; the canard, engine,
    thrust-vector and RCS terms follow in :func:`engine_canard_loads`. ``air_data_held``: ``out`` and
    ``point`` already hold the air data of this state (an evaluation there with any actuators), so only
    the surface locates and the partial sums are computed (the same arithmetic). Its callers pass the flag as
    a constant, so numba compiles two specialisations (Literal[bool]); measured side by side, that compiles
    faster than one function with a typed flag (docs/speed.md, "The first run").
    """
    if not air_data_held:
        air_data(state, env, params, veh, point, out)
    surface_partial_sums(actuators, veh, point, out)


@flat_kernel
def air_data(state, env, params, veh, point, out):
    """The state's part of :func:`aero_point_loads`: air data and mass properties into ``out``, the located
    (Mach, alpha) and the normalised body rates (bundle.MEMO_P_HAT ...) into ``point``."""
    omega_e = params[P_OMEGA_EARTH]
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = quaternion_matrix(
        state[X_QUAT], state[X_QUAT + 1], state[X_QUAT + 2], state[X_QUAT + 3])
    # air-relative velocity: inertial velocity minus the co-rotating atmosphere's, in body axes
    va0 = state[X_VELOCITY] + omega_e * state[X_POSITION + 1]
    va1 = state[X_VELOCITY + 1] - omega_e * state[X_POSITION]
    va2 = state[X_VELOCITY + 2]
    u = c00 * va0 + c10 * va1 + c20 * va2
    v = c01 * va0 + c11 * va1 + c21 * va2
    w = c02 * va0 + c12 * va1 + c22 * va2
    airspeed = math.sqrt(u * u + v * v + w * w)
    if airspeed > MIN_AIRSPEED:
        alpha = math.atan2(w, u)
        beta = math.asin(max(-1.0, min(1.0, v / airspeed)))
    else:
        alpha = 0.0
        beta = 0.0
    rho = env[E_DENSITY]
    mach = airspeed / env[E_SPEED_OF_SOUND]
    qdyn = dynamic_pressure(rho, airspeed)
    x_cg, ixx, iyy, izz = mass_properties(veh.mass_table, state[X_MASS])

    # body rate relative to the atmosphere: omega_B - C_B_I [0, 0, omega_E]
    p_rel = state[X_RATE] - c20 * omega_e
    q_rel = state[X_RATE + 1] - c21 * omega_e
    r_rel = state[X_RATE + 2] - c22 * omega_e
    v_ref = max(airspeed, MIN_AIRSPEED)
    b_ref, c_ref = params[P_B_REF], params[P_C_REF]
    point_locate_air(veh, point, mach, alpha)
    memo = point.memo
    memo[MEMO_P_HAT] = p_rel * b_ref / (2.0 * v_ref)
    memo[MEMO_Q_HAT] = q_rel * c_ref / (2.0 * v_ref)
    memo[MEMO_R_HAT] = r_rel * b_ref / (2.0 * v_ref)
    out[L_ALPHA] = alpha
    out[L_BETA] = beta
    out[L_AIRSPEED] = airspeed
    out[L_MACH] = mach
    out[L_DYNAMIC_PRESSURE] = qdyn
    out[L_HEAT_FLUX] = stagnation_heat_flux(rho, airspeed, params[P_NOSE_RADIUS])
    out[L_X_CG] = x_cg
    out[L_IXX] = ixx
    out[L_IYY] = iyy
    out[L_IZZ] = izz


@flat_kernel
def surface_partial_sums(actuators, veh, point, out):
    """The elevons' and rudder's part of :func:`aero_point_loads` on the point's air data (:func:`air_data`)."""
    memo = point.memo
    point_locate_surfaces(veh, point, actuators[U_ELEVON_LEFT], actuators[U_ELEVON_RIGHT], actuators[U_RUDDER])
    aero_partial_sums(veh, point, out[L_BETA], memo[MEMO_P_HAT], memo[MEMO_Q_HAT], memo[MEMO_R_HAT])


@entry_kernel
def engine_canard_loads(state, actuators, params, veh, point, out):
    """Second half of :func:`vehicle_loads`: canard terms, forces and moments, thrust, RCS, axial load.

    Reads the air data in ``out`` and the partial sums in ``point`` left by :func:`aero_point_loads`
    at the same state, elevons and rudder (the G&C chain calls it alone after changing only the
    equivalence ratio, the thrust elevation or the canard).
    """
    alpha, beta, mach, qdyn, x_cg = out[L_ALPHA], out[L_BETA], out[L_MACH], out[L_DYNAMIC_PRESSURE], out[L_X_CG]
    s_ref, b_ref, c_ref = params[P_S_REF], params[P_B_REF], params[P_C_REF]
    aero_total_coefficients(veh, point, mach, alpha, actuators[U_CANARD], out)
    ca, sa, cb, sb = alpha_beta_trig(point, alpha, beta)
    fx, fy, fz, mx, my, mz = aero_forces_moments_trig(out[L_COEFF + COEFF_DRAG], out[L_COEFF + COEFF_SIDE_FORCE],
                                                      out[L_COEFF + COEFF_LIFT], out[L_COEFF + COEFF_ROLL],
                                                      out[L_COEFF + COEFF_PITCH], out[L_COEFF + COEFF_YAW], qdyn,
                                                      ca, sa, cb, sb, s_ref, b_ref, c_ref, x_cg)
    out[L_F_AERO], out[L_F_AERO + 1], out[L_F_AERO + 2] = fx, fy, fz
    out[L_M_AERO], out[L_M_AERO + 1], out[L_M_AERO + 2] = mx, my, mz
    thrust, mass_flow = engine_thrust_and_mass_flow(veh, point, mach, qdyn, actuators[U_EQUIVALENCE_RATIO])
    ce, se = elevation_trig(point, actuators[U_THRUST_ELEVATION])
    tfx, tfy, tfz, tmx, tmy, tmz = thrust_force_moment_trig(thrust, ce, se, x_cg, params[P_COT_AFT_OF_MRC])
    out[L_F_THRUST], out[L_F_THRUST + 1], out[L_F_THRUST + 2] = tfx, tfy, tfz
    out[L_M_THRUST], out[L_M_THRUST + 1], out[L_M_THRUST + 2] = tmx, tmy, tmz
    out[L_M_RCS], out[L_M_RCS + 1], out[L_M_RCS + 2] = rcs_moments(
        actuators[U_RCS_X], actuators[U_RCS_Y], actuators[U_RCS_Z], qdyn, s_ref, b_ref, c_ref)
    out[L_AXIAL_LOAD] = axial_load_factor(out[L_F_AERO] + out[L_F_THRUST], state[X_MASS])
    out[L_THRUST] = thrust
    out[L_MASS_FLOW] = mass_flow


@kernel
def vehicle_loads(state, actuators, env, params, veh, point, out):
    """Aerodynamic, propulsive and RCS forces and moments and the flight loads (``L_*`` layout) into out.

    ``veh`` is the vehicle bundle (vehicle.bundle), ``point`` an AeroPoint scratch it fills.
    """
    aero_point_loads(state, actuators, env, params, veh, point, out, False)
    engine_canard_loads(state, actuators, params, veh, point, out)


@flat_kernel
def vehicle_loads_at_air_data(state, actuators, env, params, veh, point, out):
    """:func:`vehicle_loads` where ``out`` and ``point`` already hold the air data of ``state`` (an evaluation of
    the model there, with any actuators: see :func:`aero_point_loads`, ``air_data_held``)."""
    aero_point_loads(state, actuators, env, params, veh, point, out, True)
    engine_canard_loads(state, actuators, params, veh, point, out)


@kernel
def rigid_body_derivatives(state, env, loads, out):
    """State derivative (eqs 3.28, 3.32, 4.23) from precomputed loads and environment (no temporaries)."""
    mass = state[X_MASS]
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = quaternion_matrix(
        state[X_QUAT], state[X_QUAT + 1], state[X_QUAT + 2], state[X_QUAT + 3])
    f0 = loads[L_F_AERO] + loads[L_F_THRUST]
    f1 = loads[L_F_AERO + 1] + loads[L_F_THRUST + 1]
    f2 = loads[L_F_AERO + 2] + loads[L_F_THRUST + 2]
    for k in range(3):
        out[X_POSITION + k] = state[X_VELOCITY + k]
    out[X_VELOCITY] = (c00 * f0 + c01 * f1 + c02 * f2) / mass + env[E_GRAVITY]
    out[X_VELOCITY + 1] = (c10 * f0 + c11 * f1 + c12 * f2) / mass + env[E_GRAVITY + 1]
    out[X_VELOCITY + 2] = (c20 * f0 + c21 * f1 + c22 * f2) / mass + env[E_GRAVITY + 2]
    # quaternion kinematics (frames.quaternion_derivative's arithmetic)
    w, x, y, z = state[X_QUAT], state[X_QUAT + 1], state[X_QUAT + 2], state[X_QUAT + 3]
    p, q, r = state[X_RATE], state[X_RATE + 1], state[X_RATE + 2]
    out[X_QUAT] = 0.5 * (-x * p - y * q - z * r)
    out[X_QUAT + 1] = 0.5 * (w * p + y * r - z * q)
    out[X_QUAT + 2] = 0.5 * (w * q + z * p - x * r)
    out[X_QUAT + 3] = 0.5 * (w * r + x * q - y * p)
    ixx, iyy, izz = loads[L_IXX], loads[L_IYY], loads[L_IZZ]
    h0, h1, h2 = ixx * p, iyy * q, izz * r
    g0 = q * h2 - r * h1
    g1 = r * h0 - p * h2
    g2 = p * h1 - q * h0
    out[X_RATE] = (loads[L_M_AERO] + loads[L_M_THRUST] + loads[L_M_RCS] - g0) / ixx
    out[X_RATE + 1] = (loads[L_M_AERO + 1] + loads[L_M_THRUST + 1] + loads[L_M_RCS + 1] - g1) / iyy
    out[X_RATE + 2] = (loads[L_M_AERO + 2] + loads[L_M_THRUST + 2] + loads[L_M_RCS + 2] - g2) / izz
    out[X_MASS] = -loads[L_MASS_FLOW]


@kernel
def plant_derivatives(state, actuators, env, params, veh, point, loads, out):
    """Loads into ``loads``, then the 14-state derivative into ``out``."""
    vehicle_loads(state, actuators, env, params, veh, point, loads)
    rigid_body_derivatives(state, env, loads, out)


@flat_kernel
def plant_derivatives_at_air_data(state, actuators, env, params, veh, point, loads, out):
    """:func:`plant_derivatives` where ``env``, ``loads`` and ``point`` already hold an evaluation at ``state`` with
    any actuators (the environment and the air data are the state's alone): the same numbers."""
    vehicle_loads_at_air_data(state, actuators, env, params, veh, point, loads)
    rigid_body_derivatives(state, env, loads, out)
