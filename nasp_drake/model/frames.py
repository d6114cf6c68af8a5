"""Frame transformations (thesis section 3.1, eqs 3.10-3.25) and attitude quaternions.

Transformation matrices
-----------------------
Names follow the thesis: ``C_B_A`` maps the components of a vector along the
A-frame axes to its components along the B-frame axes, ``v_B = C_B_A @ v_A``
(eq 3.9 without translation). The unit-axis rotations ``C_x``, ``C_y``, ``C_z``
(eqs 3.11-3.13) are *passive*: ``C_x(a)`` maps into a frame that is rotated by
``+a`` about the common x-axis (right-hand rule). Inverses are transposes
(eq 3.16). Frames: I inertial planetocentric, R rotating planetocentric,
V vertical (north-east-down), TG groundspeed-based trajectory, AG
groundspeed-based aerodynamic (no wind: AG = AA = "A"), B body, P propulsion.

Angles: ``longitude`` tau, ``latitude`` delta (geocentric), ``gamma`` flight-path
angle, ``chi`` heading from local north (pi/2 = east), ``alpha`` angle of attack,
``beta`` sideslip, ``bank`` sigma, all in radians.

Bank-angle sign. Positive bank is right wing down: it tilts the lift to the right of
the ground velocity and turns the vehicle right (heading increases), the convention of
Mooij's lecture notes that the thesis cites and the one its own guidance laws assume
(eqs 6.13b, 6.15-6.16, 6.48 ask for a positive bank to raise the heading). Eq 3.19 as
printed, C_TG_AG = C_x(bank), has the opposite sign (it would put the lift to the
left); we use ``C_TG_AG(bank) = C_x(-bank)``, i.e. ``C_AG_TG(bank) = C_x(bank)``:
``C_TG_AG(bank) @ [0, 0, -L] = [0, +L sin(bank), -L cos(bank)]``.

Earth rotation
--------------
``C_I_R = C_z(-theta)`` (eq 3.22) with ``theta`` the Earth rotation angle, the angle
from X_I to X_R (the prime meridian). The thesis writes ``theta = omega_E * t``
with I and R coinciding at t = 0. Here simulation time ``t`` starts at 0 at
launch and the launch time ``t0`` sets the initial angle, so
``theta = theta_epoch + omega_E * (t0 + t)`` (:func:`earth_rotation_angle`),
``theta_epoch = 0`` by default (eq 3.22 as written).

Quaternions (the one convention used throughout nasp_drake)
----------------------------------------------------------
* Component order ``[w, x, y, z]``, scalar first, Hamilton product: the order of
  Drake's ``pydrake.common.eigen_geometry.Quaternion(w, x, y, z)``.
* The attitude quaternion ``q`` is that of the body frame B relative to the
  inertial frame I: ``matrix_from_quaternion(q) == C_I_B`` (it maps body
  components to inertial components), equal to Drake's
  ``Quaternion(w, x, y, z).rotation()``.
* Kinematics: ``q_dot = 0.5 * q (x) [0, omega_B]`` with ``omega_B = [p, q, r]``
  the angular velocity of B with respect to I in body axes
  (:func:`quaternion_derivative`).
* Thesis eq 3.32 states the same kinematics for a scalar-last quaternion
  ``[q1, q2, q3, q4]`` whose vector part has the opposite sign; its matrix is
  reproduced exactly by ``[q1, q2, q3, q4] = [-x, -y, -z, w]`` (or the
  equivalent ``[x, y, z, -w]``), i.e. the thesis's ``q_I,B`` is the conjugate,
  scalar-last form of ours.
* :func:`quaternion_from_matrix` returns the representative with ``w >= 0``
  (the "shortest rotation", section 3.1.1).

Every function here is an ``@numba.njit(cache=True)`` kernel over floats and
float64 arrays; each allocates and returns new contiguous arrays.
"""

import math

import numpy as np
from numba import njit

from .environment.earth import OMEGA_EARTH

#: Earth rotation angle at J2000.0 (2000-01-01 12:00 UT1) [rad]: IAU 2000
#: ERA = 2 pi * 0.7790572732640 (IERS Conventions 2010, eq 5.15), 280.46 deg.
#: TUDAT's default Earth orientation (SPICE, epoch 0 = J2000) starts here rather than
#: at the 0 that section 3.1.3 states; the thesis's RAAN values (about 303 deg
#: initial, 306 deg target, Tables 5.10 and 8.11, for a launch at 23.433 deg longitude)
#: only follow with this offset. Pass it as ``theta_epoch`` to reproduce them.
EARTH_ROTATION_ANGLE_J2000 = 2.0 * math.pi * 0.7790572732640

TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------- small helpers


@njit(cache=True)
def wrap_two_pi(angle):
    """Angle wrapped into [0, 2 pi)."""
    a = angle - TWO_PI * math.floor(angle / TWO_PI)
    if a >= TWO_PI or a < 0.0:  # rounding for angles a hair below a multiple of 2 pi
        a = 0.0
    return a


@njit(cache=True)
def wrap_pi(angle):
    """Angle wrapped into [-pi, pi)."""
    return wrap_two_pi(angle + math.pi) - math.pi


@njit(cache=True)
def mat3_mul(a, b):
    """3x3 matrix product a @ b (explicit loops: no BLAS call, any memory layout)."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
    return out


@njit(cache=True)
def mat3_vec(a, v):
    """3x3 matrix times 3-vector, a @ v."""
    out = np.empty(3)
    for i in range(3):
        out[i] = a[i, 0] * v[0] + a[i, 1] * v[1] + a[i, 2] * v[2]
    return out


@njit(cache=True)
def mat3_transpose(a):
    """Contiguous transpose of a 3x3 matrix (the inverse of a rotation, eq 3.16)."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[j, i]
    return out


@njit(cache=True)
def cross3(a, b):
    """Cross product a x b of two 3-vectors."""
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


# ---------------------------------------------------------------- unit-axis rotations


@njit(cache=True)
def C_x(angle):
    """Passive rotation about x by ``angle``, eq 3.11 (eq 3.10 with 3.10c read as z_B = -y_A sin + z_A cos)."""
    c = math.cos(angle)
    s = math.sin(angle)
    out = np.zeros((3, 3))
    out[0, 0] = 1.0
    out[1, 1] = c
    out[1, 2] = s
    out[2, 1] = -s
    out[2, 2] = c
    return out


@njit(cache=True)
def C_y(angle):
    """Passive rotation about y by ``angle``, eq 3.12."""
    c = math.cos(angle)
    s = math.sin(angle)
    out = np.zeros((3, 3))
    out[0, 0] = c
    out[0, 2] = -s
    out[1, 1] = 1.0
    out[2, 0] = s
    out[2, 2] = c
    return out


@njit(cache=True)
def C_z(angle):
    """Passive rotation about z by ``angle``, eq 3.13."""
    c = math.cos(angle)
    s = math.sin(angle)
    out = np.zeros((3, 3))
    out[0, 0] = c
    out[0, 1] = s
    out[1, 0] = -s
    out[1, 1] = c
    out[2, 2] = 1.0
    return out


# ---------------------------------------------------------------- named transformations


@njit(cache=True)
def C_B_P(elevation, azimuth):
    """Propulsion to body frame, eq 3.17: C_z(-azimuth) C_y(-elevation) (thrust elevation eps_T, azimuth psi_T)."""
    return mat3_mul(C_z(-azimuth), C_y(-elevation))


@njit(cache=True)
def C_A_B(alpha, beta):
    """Body to aerodynamic frame, eq 3.18: C_z(beta) C_y(-alpha).

    Its first row is the velocity direction in body axes,
    [cos a cos b, sin b, sin a cos b].
    """
    return mat3_mul(C_z(beta), C_y(-alpha))


@njit(cache=True)
def C_B_A(alpha, beta):
    """Aerodynamic to body frame, transpose of eq 3.18."""
    return mat3_mul(C_y(alpha), C_z(-beta))


@njit(cache=True)
def C_TG_AG(bank):
    """Aerodynamic to trajectory frame: C_x(-bank) (eq 3.19 with the sign of the module docstring)."""
    return C_x(-bank)


@njit(cache=True)
def C_AG_TG(bank):
    """Trajectory to aerodynamic frame: C_x(bank), transpose of C_TG_AG."""
    return C_x(bank)


@njit(cache=True)
def C_V_TG(gamma, chi):
    """Trajectory to vertical frame, eq 3.20: C_z(-chi) C_y(-gamma)."""
    return mat3_mul(C_z(-chi), C_y(-gamma))


@njit(cache=True)
def C_TG_V(gamma, chi):
    """Vertical to trajectory frame, transpose of eq 3.20."""
    return mat3_mul(C_y(gamma), C_z(chi))


@njit(cache=True)
def C_R_V(longitude, latitude):
    """Vertical (NED) to rotating frame, eq 3.21: C_z(-longitude) C_y(pi/2 + latitude).

    Element (3,3) is -sin(latitude); eq 3.21 prints +sin(latitude), a typo
    (the down axis must point to the centre).
    """
    return mat3_mul(C_z(-longitude), C_y(0.5 * math.pi + latitude))


@njit(cache=True)
def C_V_R(longitude, latitude):
    """Rotating to vertical (NED) frame, transpose of eq 3.21."""
    return mat3_mul(C_y(-0.5 * math.pi - latitude), C_z(longitude))


@njit(cache=True)
def C_I_R(rotation_angle):
    """Rotating to inertial frame, eq 3.22: C_z(-theta) with theta the Earth rotation angle."""
    return C_z(-rotation_angle)


@njit(cache=True)
def C_R_I(rotation_angle):
    """Inertial to rotating frame, transpose of eq 3.22: C_z(theta)."""
    return C_z(rotation_angle)


@njit(cache=True)
def earth_rotation_angle(t, t0, omega=OMEGA_EARTH, theta_epoch=0.0):
    """Earth rotation angle theta [rad] at simulation time ``t`` [s] after a launch at time ``t0`` [s].

    theta = theta_epoch + omega (t0 + t); eq 3.22 has theta_epoch = 0 (I and R
    coincide at launch time 0). Not wrapped, so that it stays smooth in time.
    """
    return theta_epoch + omega * (t0 + t)


@njit(cache=True)
def C_TG_B(alpha, beta, bank):
    """Body to groundspeed-based trajectory frame, C_TG_AG(bank) C_A_B(alpha, beta) (no wind)."""
    return mat3_mul(C_TG_AG(bank), C_A_B(alpha, beta))


@njit(cache=True)
def C_V_B(gamma, chi, alpha, beta, bank):
    """Body to vertical frame, C_V_TG(gamma, chi) C_TG_AG(bank) C_A_B(alpha, beta)."""
    return mat3_mul(C_V_TG(gamma, chi), C_TG_B(alpha, beta, bank))


@njit(cache=True)
def C_I_B(rotation_angle, longitude, latitude, gamma, chi, alpha, beta, bank):
    """Body to inertial frame, eq 3.23: C_I_R C_R_V C_V_TG C_TG_AG C_A_B."""
    c_i_v = mat3_mul(C_I_R(rotation_angle), C_R_V(longitude, latitude))
    return mat3_mul(c_i_v, C_V_B(gamma, chi, alpha, beta, bank))


@njit(cache=True)
def C_B_I(rotation_angle, longitude, latitude, gamma, chi, alpha, beta, bank):
    """Inertial to body frame, transpose of eq 3.23 (used in eq 3.25)."""
    return mat3_transpose(C_I_B(rotation_angle, longitude, latitude, gamma, chi, alpha, beta, bank))


# ---------------------------------------------------------------- quaternions [w, x, y, z]


@njit(cache=True)
def matrix_from_quaternion(q):
    """Rotation matrix C_I_B of the unit quaternion q = [w, x, y, z] (Drake's Quaternion.rotation()).

    q need not be exactly unit: it is normalised first.
    """
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w = q[0] / n
    x = q[1] / n
    y = q[2] / n
    z = q[3] / n
    out = np.empty((3, 3))
    out[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[0, 1] = 2.0 * (x * y - w * z)
    out[0, 2] = 2.0 * (x * z + w * y)
    out[1, 0] = 2.0 * (x * y + w * z)
    out[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[1, 2] = 2.0 * (y * z - w * x)
    out[2, 0] = 2.0 * (x * z - w * y)
    out[2, 1] = 2.0 * (y * z + w * x)
    out[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


@njit(cache=True)
def quaternion_from_matrix(c):
    """Unit quaternion [w, x, y, z] with w >= 0 of the rotation matrix C_I_B (Shepperd's method).

    Picks the largest of w^2, x^2, y^2, z^2 to divide by, so it is accurate for
    every rotation, including half turns.
    """
    trace = c[0, 0] + c[1, 1] + c[2, 2]
    q = np.empty(4)
    if trace >= c[0, 0] and trace >= c[1, 1] and trace >= c[2, 2]:
        w = 0.5 * math.sqrt(max(1.0 + trace, 0.0))
        f = 0.25 / w
        q[0] = w
        q[1] = (c[2, 1] - c[1, 2]) * f
        q[2] = (c[0, 2] - c[2, 0]) * f
        q[3] = (c[1, 0] - c[0, 1]) * f
    elif c[0, 0] >= c[1, 1] and c[0, 0] >= c[2, 2]:
        x = 0.5 * math.sqrt(max(1.0 + 2.0 * c[0, 0] - trace, 0.0))
        f = 0.25 / x
        q[0] = (c[2, 1] - c[1, 2]) * f
        q[1] = x
        q[2] = (c[0, 1] + c[1, 0]) * f
        q[3] = (c[0, 2] + c[2, 0]) * f
    elif c[1, 1] >= c[2, 2]:
        y = 0.5 * math.sqrt(max(1.0 + 2.0 * c[1, 1] - trace, 0.0))
        f = 0.25 / y
        q[0] = (c[0, 2] - c[2, 0]) * f
        q[1] = (c[0, 1] + c[1, 0]) * f
        q[2] = y
        q[3] = (c[1, 2] + c[2, 1]) * f
    else:
        z = 0.5 * math.sqrt(max(1.0 + 2.0 * c[2, 2] - trace, 0.0))
        f = 0.25 / z
        q[0] = (c[1, 0] - c[0, 1]) * f
        q[1] = (c[0, 2] + c[2, 0]) * f
        q[2] = (c[1, 2] + c[2, 1]) * f
        q[3] = z
    if q[0] < 0.0:
        for k in range(4):
            q[k] = -q[k]
    return quaternion_normalize(q)


@njit(cache=True)
def quaternion_normalize(q):
    """q / |q| (new array; the sign is kept)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    out = np.empty(4)
    for k in range(4):
        out[k] = q[k] / n
    return out


@njit(cache=True)
def quaternion_multiply(p, q):
    """Hamilton product p (x) q of quaternions [w, x, y, z].

    matrix_from_quaternion(p (x) q) = matrix_from_quaternion(p) @ matrix_from_quaternion(q).
    """
    out = np.empty(4)
    out[0] = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3]
    out[1] = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2]
    out[2] = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1]
    out[3] = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]
    return out


@njit(cache=True)
def quaternion_conjugate(q):
    """[w, -x, -y, -z]: the inverse rotation of a unit quaternion (C_B_I for q of C_I_B)."""
    out = np.empty(4)
    out[0] = q[0]
    out[1] = -q[1]
    out[2] = -q[2]
    out[3] = -q[3]
    return out


@njit(cache=True)
def quaternion_derivative(q, omega_B):
    """q_dot = 0.5 q (x) [0, omega_B] (eq 3.32 in our ordering).

    omega_B = [p, q, r] [rad/s] is the angular velocity of B w.r.t. I in body axes.
    """
    w = q[0]
    x = q[1]
    y = q[2]
    z = q[3]
    p = omega_B[0]
    qq = omega_B[1]
    r = omega_B[2]
    out = np.empty(4)
    out[0] = 0.5 * (-x * p - y * qq - z * r)
    out[1] = 0.5 * (w * p + y * r - z * qq)
    out[2] = 0.5 * (w * qq + z * p - x * r)
    out[3] = 0.5 * (w * r + x * qq - y * p)
    return out
