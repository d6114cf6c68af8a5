"""Flight condition from the inertial state, and the initial state of thesis sections 5.2.3 / 5.3.

Spherical, non-rotating-atmosphere (no wind) quantities over the spherical
Earth of radius R_EARTH_MEAN, all relative to the rotating frame R
(Table 3.1): altitude, geocentric latitude, longitude, groundspeed,
flight-path angle and heading of the ground velocity, and the aerodynamic
angles of the body with respect to the groundspeed-based trajectory frame TG.
Frame and quaternion conventions: :mod:`nasp_drake.model.frames`.

Flight-state vector layout (``FS_*`` indices; SI units, radians):

===========================  =========================================================
FS_ALTITUDE                  |r| - R_EARTH_MEAN [m]
FS_RADIUS                    |r| [m]
FS_LATITUDE                  geocentric latitude delta, [-pi/2, pi/2]
FS_LONGITUDE                 longitude tau in the R-frame, [0, 2 pi) (Table 3.1)
FS_GROUND_SPEED              |v_R| [m/s], v_R = C_R_I (v_I - omega_E x r_I)
FS_INERTIAL_SPEED            |v_I| [m/s]
FS_FLIGHT_PATH_ANGLE         gamma_G of v_R above the local horizontal, [-pi/2, pi/2]
FS_HEADING                   chi_G of v_R from local north, pi/2 = east, (-pi, pi]
FS_ANGLE_OF_ATTACK           alpha
FS_SIDESLIP                  beta, [-pi/2, pi/2]
FS_BANK                      sigma_G (sign of eq 3.19, see frames), (-pi, pi]
FS_VELOCITY_NORTH/EAST/DOWN  ground velocity along the V (NED) axes [m/s]
===========================  =========================================================

The aerodynamic angles come from C_TG_B = C_TG_V C_V_R C_R_I C_I_B, which
eqs 3.18-3.19 factor as C_x(sigma) C_z(beta) C_y(-alpha):

    C_TG_B[0] = [cos a cos b, sin b, sin a cos b]   (velocity direction in body axes)
    C_TG_B[1, 1] = cos s cos b,   C_TG_B[2, 1] = -sin s cos b

so alpha = atan2(C[0,2], C[0,0]), beta = asin(C[0,1]), sigma = atan2(-C[2,1], C[1,1]).
Singular (angles then arbitrary but finite) at zero groundspeed, gamma = +-90 deg,
beta = +-90 deg and the poles.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import register_jitable

from ..runtime.jit import kernel

from .environment.earth import OMEGA_EARTH, R_EARTH_MEAN
from .frames import (C_I_B, C_R_I, C_I_R, C_R_V, C_V_TG, cross3, mat3_mul, mat3_transpose, mat3_vec,
                     quaternion_from_matrix, wrap_two_pi)
from .mission import MISSION
from .vehicle import model as VM

FS_ALTITUDE = 0
FS_RADIUS = 1
FS_LATITUDE = 2
FS_LONGITUDE = 3
FS_GROUND_SPEED = 4
FS_INERTIAL_SPEED = 5
FS_FLIGHT_PATH_ANGLE = 6
FS_HEADING = 7
FS_ANGLE_OF_ATTACK = 8
FS_SIDESLIP = 9
FS_BANK = 10
FS_VELOCITY_NORTH = 11
FS_VELOCITY_EAST = 12
FS_VELOCITY_DOWN = 13
FS_SIZE = 14


# ---------------------------------------------------------------- kernels: state -> flight condition


@kernel
def spherical_position(r_R):
    """(radius [m], longitude in [0, 2 pi), geocentric latitude) of a rotating-frame position."""
    horizontal = math.sqrt(r_R[0] * r_R[0] + r_R[1] * r_R[1])
    radius = math.sqrt(horizontal * horizontal + r_R[2] * r_R[2])
    longitude = wrap_two_pi(math.atan2(r_R[1], r_R[0]))
    latitude = math.atan2(r_R[2], horizontal)
    return radius, longitude, latitude


@njit(cache=True)
def ground_velocity_R(r_I, v_I, rotation_angle, omega=OMEGA_EARTH):
    """Velocity relative to the rotating Earth in R-axes: C_R_I (v_I - omega x r_I) [m/s]."""
    v_rel = np.empty(3)
    v_rel[0] = v_I[0] + omega * r_I[1]
    v_rel[1] = v_I[1] - omega * r_I[0]
    v_rel[2] = v_I[2]
    return mat3_vec(C_R_I(rotation_angle), v_rel)


@kernel
def speed_flight_path_heading(v_V):
    """(speed [m/s], flight-path angle, heading) of a velocity in V (north-east-down) axes."""
    horizontal = math.sqrt(v_V[0] * v_V[0] + v_V[1] * v_V[1])
    speed = math.sqrt(horizontal * horizontal + v_V[2] * v_V[2])
    gamma = math.atan2(-v_V[2], horizontal)
    chi = math.atan2(v_V[1], v_V[0])
    return speed, gamma, chi


@kernel
def aerodynamic_angles_from_C_TG_B(c):
    """(alpha, beta, bank) from the body-to-trajectory matrix C_TG_B = C_x(-bank) C_z(beta) C_y(-alpha)."""
    s_beta = min(1.0, max(-1.0, c[0, 1]))
    alpha = math.atan2(c[0, 2], c[0, 0])
    beta = math.asin(s_beta)
    bank = math.atan2(c[2, 1], c[1, 1])
    return alpha, beta, bank


# Allocation-free forms of the frames.py matrices for the kernel below, on row-major 9-tuples held in
# registers. Each performs the arithmetic of its frames.py counterpart term by term (zeros and ones
# included), so the flight state is bit-identical to the one built from the array functions.

@register_jitable
def _t_C_z(angle):
    """frames.C_z as a 9-tuple."""
    c = math.cos(angle)
    s = math.sin(angle)
    return (c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)


@register_jitable
def _t_C_y(angle):
    """frames.C_y as a 9-tuple."""
    c = math.cos(angle)
    s = math.sin(angle)
    return (c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)


@register_jitable
def _t_mul(a, b):
    """frames.mat3_mul on 9-tuples."""
    return (a[0] * b[0] + a[1] * b[3] + a[2] * b[6], a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
            a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
            a[3] * b[0] + a[4] * b[3] + a[5] * b[6], a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
            a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
            a[6] * b[0] + a[7] * b[3] + a[8] * b[6], a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
            a[6] * b[2] + a[7] * b[5] + a[8] * b[8])


@register_jitable
def _t_vec(a, v0, v1, v2):
    """frames.mat3_vec on a 9-tuple and three floats."""
    return (a[0] * v0 + a[1] * v1 + a[2] * v2, a[3] * v0 + a[4] * v1 + a[5] * v2, a[6] * v0 + a[7] * v1 + a[8] * v2)


@register_jitable
def _t_matrix_from_quaternion(q):
    """frames.matrix_from_quaternion as a 9-tuple."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w = q[0] / n
    x = q[1] / n
    y = q[2] / n
    z = q[3] / n
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
            2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
            2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))


@kernel
def flight_state_kernel(r_I, v_I, q, rotation_angle, omega, out):
    """Fill out[0:FS_SIZE] (``FS_*`` layout) from r_I [m], v_I [m/s], q = [w,x,y,z] of C_I_B and theta [rad].

    The chain of frames C_TG_B = C_TG_V C_V_R C_R_I C_I_B (eqs 3.18-3.22) on register tuples: no
    array is allocated (the G&C chain calls this at every update instant).
    """
    c_r_i = _t_C_z(rotation_angle)  # C_R_I, transpose of eq 3.22
    r_R0, r_R1, r_R2 = _t_vec(c_r_i, r_I[0], r_I[1], r_I[2])
    # spherical_position
    horizontal = math.sqrt(r_R0 * r_R0 + r_R1 * r_R1)
    radius = math.sqrt(horizontal * horizontal + r_R2 * r_R2)
    longitude = wrap_two_pi(math.atan2(r_R1, r_R0))
    latitude = math.atan2(r_R2, horizontal)
    c_v_r = _t_mul(_t_C_y(-0.5 * math.pi - latitude), _t_C_z(longitude))  # C_V_R, transpose of eq 3.21
    # ground_velocity_R: C_R_I (v_I - omega x r_I)
    g0, g1, g2 = _t_vec(_t_C_z(rotation_angle), v_I[0] + omega * r_I[1], v_I[1] - omega * r_I[0], v_I[2])
    v_V0, v_V1, v_V2 = _t_vec(c_v_r, g0, g1, g2)
    # speed_flight_path_heading
    horizontal_v = math.sqrt(v_V0 * v_V0 + v_V1 * v_V1)
    ground_speed = math.sqrt(horizontal_v * horizontal_v + v_V2 * v_V2)
    gamma = math.atan2(-v_V2, horizontal_v)
    chi = math.atan2(v_V1, v_V0)

    c_tg_v = _t_mul(_t_C_y(gamma), _t_C_z(chi))  # C_TG_V, transpose of eq 3.20
    c_tg_i = _t_mul(c_tg_v, _t_mul(c_v_r, c_r_i))
    c = _t_mul(c_tg_i, _t_matrix_from_quaternion(q))
    # aerodynamic_angles_from_C_TG_B
    s_beta = min(1.0, max(-1.0, c[1]))
    alpha = math.atan2(c[2], c[0])
    beta = math.asin(s_beta)
    bank = math.atan2(c[7], c[4])

    out[FS_ALTITUDE] = radius - R_EARTH_MEAN
    out[FS_RADIUS] = radius
    out[FS_LATITUDE] = latitude
    out[FS_LONGITUDE] = longitude
    out[FS_GROUND_SPEED] = ground_speed
    out[FS_INERTIAL_SPEED] = math.sqrt(v_I[0] * v_I[0] + v_I[1] * v_I[1] + v_I[2] * v_I[2])
    out[FS_FLIGHT_PATH_ANGLE] = gamma
    out[FS_HEADING] = chi
    out[FS_ANGLE_OF_ATTACK] = alpha
    out[FS_SIDESLIP] = beta
    out[FS_BANK] = bank
    out[FS_VELOCITY_NORTH] = v_V0
    out[FS_VELOCITY_EAST] = v_V1
    out[FS_VELOCITY_DOWN] = v_V2


@njit(cache=True)
def flight_state_array(r_I, v_I, q, rotation_angle, omega=OMEGA_EARTH):
    """Flight-state vector (new array, ``FS_*`` layout); see :func:`flight_state_kernel`."""
    out = np.empty(FS_SIZE)
    flight_state_kernel(r_I, v_I, q, rotation_angle, omega, out)
    return out


# ---------------------------------------------------------------- kernels: initial state


@njit(cache=True)
def initial_state_kernel(
    radius, longitude, latitude, ground_speed, flight_path_angle, heading, alpha, beta, bank, rotation_angle, omega
):
    """Inertial initial state from spherical elements and aerodynamic angles (sections 3.1.3, 5.2.3).

    r_R = C_R_V [0, 0, -radius], v_R = C_R_V C_V_TG [V_G, 0, 0],
    r_I = C_I_R r_R, v_I = C_I_R (v_R + omega x r_R),
    C_I_B by eq 3.23, q = quaternion_from_matrix(C_I_B) and, the vehicle being at
    rest relative to R (eq 3.24), omega_B = C_B_I [0, 0, omega] (eq 3.25).
    ``rotation_angle`` is the Earth rotation angle at launch (frames.earth_rotation_angle(0, t0)).
    Returns (r_I [m], v_I [m/s], q [w, x, y, z], omega_B [rad/s]).
    """
    c_r_v = C_R_V(longitude, latitude)
    r_R = mat3_vec(c_r_v, np.array([0.0, 0.0, -radius]))
    v_R = mat3_vec(mat3_mul(c_r_v, C_V_TG(flight_path_angle, heading)), np.array([ground_speed, 0.0, 0.0]))
    transport = cross3(np.array([0.0, 0.0, omega]), r_R)
    for k in range(3):
        v_R[k] += transport[k]
    c_i_r = C_I_R(rotation_angle)
    r_I = mat3_vec(c_i_r, r_R)
    v_I = mat3_vec(c_i_r, v_R)

    c_i_b = C_I_B(rotation_angle, longitude, latitude, flight_path_angle, heading, alpha, beta, bank)
    q = quaternion_from_matrix(c_i_b)
    omega_B = mat3_vec(mat3_transpose(c_i_b), np.array([0.0, 0.0, omega]))
    return r_I, v_I, q, omega_B


@kernel
def ground_heading_for_inclination(inclination, latitude, inertial_speed, equatorial_surface_speed):
    """Ground-relative heading [rad] that puts a speed ``inertial_speed`` into ``inclination`` (eqs 5.15-5.16).

    chi_I = asin(sin i / cos delta)                                            (eq 5.15)
    chi_R = atan2(V sin chi_I - V_E cos delta, V cos chi_I)                    (eq 5.16)
    with V_E = omega_E R_E. Northbound (ascending) branch. Where |delta| > i the
    thesis law has no solution; the ratio is clipped to 1 (chi_I = 90 deg, the
    heading at the orbit's maximum latitude) instead of failing.
    """
    ratio = math.sin(inclination) / math.cos(latitude)
    ratio = min(1.0, max(-1.0, ratio))
    chi_inertial = math.asin(ratio)
    east = inertial_speed * math.sin(chi_inertial) - equatorial_surface_speed * math.cos(latitude)
    north = inertial_speed * math.cos(chi_inertial)
    return math.atan2(east, north)


# ---------------------------------------------------------------- friendly API


def _default_launch_heading():
    # Table 5.12 heading comes from eqs 5.15-5.16 for the mission's target orbit (Table 5.10:
    # circular, 120 km, i = 45 deg) launched from its site (the equator): about 42.49 deg.
    target, site = MISSION.target, MISSION.launch_site
    return float(
        ground_heading_for_inclination(
            target.inclination_rad, site.latitude_rad, target.speed_ms, OMEGA_EARTH * R_EARTH_MEAN
        )
    )


@dataclass(frozen=True)
class InitialConditions:
    """Initial state of the ascent, thesis Tables 5.12 (translational) and 5.13 (rotational).

    SI units and radians. The body rates are not a field: the vehicle starts at
    rest relative to the rotating Earth, so omega_B = C_B_I [0, 0, omega_E]
    (eq 3.25; Table 5.13 lists omega_I = [0, 0, 4.18e-3 deg/s], Earth's rate).
    """

    altitude: float = MISSION.launch_site.altitude_m  # [m] above R_EARTH_MEAN; Table 5.12 distance R_E
    longitude: float = MISSION.launch_site.longitude_rad  # [rad] Table 5.12: 23.433 deg
    latitude: float = MISSION.launch_site.latitude_rad  # [rad] geocentric, Table 5.12: 0 deg
    ground_speed: float = MISSION.launch_site.ground_speed_ms  # [m/s] relative to the R-frame, Table 5.12
    flight_path_angle: float = MISSION.launch_site.flight_path_angle_rad  # [rad] of the ground velocity, Table 5.12
    # Table 5.12 gives the heading as [0, 90] deg, set by eqs 5.15 (or 5.29) and 5.16;
    # the default is the eq 5.15-5.16 value for i = 45 deg from the equator, 42.49 deg.
    heading: float = _default_launch_heading()  # [rad] from local north, pi/2 = east
    angle_of_attack: float = MISSION.launch_site.angle_of_attack_rad  # [rad] Table 5.13: 5 deg
    sideslip: float = MISSION.launch_site.sideslip_rad  # [rad] Table 5.13: 0 deg
    bank: float = MISSION.launch_site.bank_rad  # [rad] Table 5.13: 0 deg
    launch_time: float = 0.0  # [s] t0 (delayed launch > 0, Table 8.10); Earth angle at launch = epoch + omega_E t0
    # Earth rotation angle at t0 = 0: 0 per eq 3.22; frames.EARTH_ROTATION_ANGLE_J2000
    # (TUDAT's J2000 orientation) reproduces the thesis's RAAN values (Tables 5.10, 8.11: 306 deg).
    earth_rotation_angle_epoch: float = 0.0  # [rad]

    @property
    def radius(self) -> float:
        """Distance from the Earth's centre [m]."""
        return R_EARTH_MEAN + self.altitude

    def earth_rotation_angle(self, omega_earth=OMEGA_EARTH) -> float:
        """Earth rotation angle at launch [rad]: theta_epoch + omega_E t0."""
        return self.earth_rotation_angle_epoch + omega_earth * self.launch_time


class InitialState(NamedTuple):
    """Inertial initial state (quaternion convention: :mod:`nasp_drake.model.frames`)."""

    position_I: np.ndarray  # [m]
    velocity_I: np.ndarray  # [m/s]
    quaternion_I_B: np.ndarray  # [w, x, y, z], rotation matrix C_I_B
    body_rate_B: np.ndarray  # [rad/s], omega of B w.r.t. I in body axes
    earth_rotation_angle: float  # [rad] at launch (simulation time 0)

    def state_vector(self, mass_kg: float) -> np.ndarray:
        """The plant's 14-state vector (model.vehicle.layout.STATE) of this state with ``mass_kg``."""
        return plant_state_vector(self.position_I, self.velocity_I, self.quaternion_I_B, self.body_rate_B, mass_kg)


def initial_state(conditions: InitialConditions = InitialConditions(), omega_earth=OMEGA_EARTH) -> InitialState:
    """Inertial position, velocity, attitude quaternion and body rates of ``conditions`` at launch.

    ``omega_earth=0`` gives a non-rotating Earth (ground velocity = inertial velocity).
    """
    theta = conditions.earth_rotation_angle(omega_earth)
    r_I, v_I, q, omega_B = initial_state_kernel(
        float(conditions.radius),
        float(conditions.longitude),
        float(conditions.latitude),
        float(conditions.ground_speed),
        float(conditions.flight_path_angle),
        float(conditions.heading),
        float(conditions.angle_of_attack),
        float(conditions.sideslip),
        float(conditions.bank),
        float(theta),
        float(omega_earth),
    )
    return InitialState(r_I, v_I, q, omega_B, float(theta))


class FlightState(NamedTuple):
    """Flight condition (SI units, radians); field order = the ``FS_*`` layout."""

    altitude: float  # [m]
    radius: float  # [m]
    latitude: float  # [rad] geocentric
    longitude: float  # [rad] in [0, 2 pi)
    ground_speed: float  # [m/s]
    inertial_speed: float  # [m/s]
    flight_path_angle: float  # [rad] of the ground velocity
    heading: float  # [rad] of the ground velocity, from north, pi/2 = east
    angle_of_attack: float  # [rad]
    sideslip: float  # [rad]
    bank: float  # [rad]
    velocity_north: float  # [m/s] ground velocity
    velocity_east: float  # [m/s]
    velocity_down: float  # [m/s]


def flight_state(
    position_I, velocity_I, quaternion_I_B, earth_rotation_angle, omega_earth=OMEGA_EARTH
) -> FlightState:
    """Flight condition of an inertial state at Earth rotation angle ``earth_rotation_angle`` [rad].

    Get the angle from frames.earth_rotation_angle(t, t0) for simulation time t after launch time t0.
    """
    r = np.ascontiguousarray(position_I, dtype=float)
    v = np.ascontiguousarray(velocity_I, dtype=float)
    q = np.ascontiguousarray(quaternion_I_B, dtype=float)
    if r.shape != (3,) or v.shape != (3,) or q.shape != (4,):
        raise ValueError(f"expected 3-, 3- and 4-vectors, got shapes {r.shape}, {v.shape}, {q.shape}")
    values = flight_state_array(r, v, q, float(earth_rotation_angle), float(omega_earth))
    return FlightState(*(float(x) for x in values))


def C_I_B_from_flight_state(state: FlightState, earth_rotation_angle) -> np.ndarray:
    """Body-to-inertial matrix (eq 3.23) rebuilt from a FlightState's angles."""
    return C_I_B(
        float(earth_rotation_angle),
        state.longitude,
        state.latitude,
        state.flight_path_angle,
        state.heading,
        state.angle_of_attack,
        state.sideslip,
        state.bank,
    )


__all__ = [
    "FS_ALTITUDE",
    "FS_RADIUS",
    "FS_LATITUDE",
    "FS_LONGITUDE",
    "FS_GROUND_SPEED",
    "FS_INERTIAL_SPEED",
    "FS_FLIGHT_PATH_ANGLE",
    "FS_HEADING",
    "FS_ANGLE_OF_ATTACK",
    "FS_SIDESLIP",
    "FS_BANK",
    "FS_VELOCITY_NORTH",
    "FS_VELOCITY_EAST",
    "FS_VELOCITY_DOWN",
    "FS_SIZE",
    "FlightState",
    "InitialConditions",
    "InitialState",
    "aerodynamic_angles_from_C_TG_B",
    "flight_state",
    "flight_state_array",
    "flight_state_kernel",
    "ground_heading_for_inclination",
    "ground_velocity_R",
    "initial_state",
    "initial_state_kernel",
    "spherical_position",
    "speed_flight_path_heading",
    "C_I_B_from_flight_state",
]


# flight-condition vector: the flight_state FS_* layout followed by these
FC_MACH, FC_DYNAMIC_PRESSURE, FC_HEAT_FLUX, FC_AXIAL_ACCELERATION, FC_SIZE = FS_SIZE, FS_SIZE + 1, FS_SIZE + 2, FS_SIZE + 3, FS_SIZE + 4


def flight_condition(time, state, env, loads, params, out):
    """Flight-condition vector (FS_* then FC_*) from the state and the loads of the same instant."""
    angle = params[VM.P_EARTH_ANGLE_AT_T0] + params[VM.P_OMEGA_EARTH] * time
    flight_state_kernel(state[VM.X_POSITION:VM.X_POSITION + 3], state[VM.X_VELOCITY:VM.X_VELOCITY + 3],
                        state[VM.X_QUAT:VM.X_QUAT + 4], angle, params[VM.P_OMEGA_EARTH], out)
    out[FC_MACH] = loads[VM.L_MACH]
    out[FC_DYNAMIC_PRESSURE] = loads[VM.L_DYNAMIC_PRESSURE]
    out[FC_HEAT_FLUX] = loads[VM.L_HEAT_FLUX]
    out[FC_AXIAL_ACCELERATION] = loads[VM.L_AXIAL_LOAD]


def plant_state_vector(position_I, velocity_I, quaternion_I_B, body_rate_B, mass_kg) -> np.ndarray:
    """The plant's 14-state vector, every slot by its layout name (model.vehicle.layout.STATE)."""
    x = np.empty(VM.X_SIZE)
    x[VM.X_POSITION:VM.X_POSITION + 3] = position_I
    x[VM.X_VELOCITY:VM.X_VELOCITY + 3] = velocity_I
    x[VM.X_QUAT:VM.X_QUAT + 4] = quaternion_I_B
    x[VM.X_RATE:VM.X_RATE + 3] = body_rate_B
    x[VM.X_MASS] = mass_kg
    return x
