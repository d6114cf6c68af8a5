"""Kepler elements from and to inertial Cartesian states (thesis section 3.1.1, Table 3.2).

Element vector layout (named indices ``KEP_*``; angles in radians):

====================  ================================================  ===========
index                 element                                           range
====================  ================================================  ===========
KEP_SEMI_MAJOR_AXIS   a [m] (negative for hyperbolae, inf for e = 1)
KEP_ECCENTRICITY      e [-]                                             >= 0
KEP_INCLINATION       i                                                 [0, pi]
KEP_RAAN              right ascension of the ascending node, Omega      [0, 2 pi)
KEP_ARG_PERICENTRE    argument of pericentre, omega                     [0, 2 pi)
KEP_TRUE_ANOMALY      true anomaly, nu                                  [0, 2 pi)
KEP_MEAN_ANOMALY      mean anomaly M (eq 3.2)                           [0, 2 pi) if e < 1
====================  ================================================  ===========

Singular orbits (never NaN; the convention is the one that makes
``state -> elements -> state`` exact):

* near-equatorial, ``sin i < INCLINATION_TOLERANCE``: the node line is
  undefined. RAAN is set to 0 and the inertial X axis is taken as the node
  line, so the argument of pericentre becomes the longitude of pericentre
  (measured in the direction of motion: for retrograde orbits, i = pi, clockwise
  seen from +Z).
* near-circular, ``e < ECCENTRICITY_TOLERANCE``: the pericentre is undefined.
  The argument of pericentre is set to 0, so the true (and mean) anomaly
  become the argument of latitude, measured from the node line (or from +X if
  also equatorial: the true longitude).

The mean anomaly is M = E - e sin E (elliptic), M = e sinh F - F (hyperbolic,
unbounded, with nu taken in (-pi, pi) for it), M = D + D^3/3, D = tan(nu/2)
(parabolic, Barker). Eq 3.3 of the thesis prints the mean motion as
sqrt(mu^3 / a); it is sqrt(mu / a^3) (:func:`mean_motion`).
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .environment.earth import MU_EARTH
from .frames import C_x, C_z, cross3, mat3_mul, mat3_vec, wrap_two_pi

KEP_SEMI_MAJOR_AXIS = 0
KEP_ECCENTRICITY = 1
KEP_INCLINATION = 2
KEP_RAAN = 3
KEP_ARG_PERICENTRE = 4
KEP_TRUE_ANOMALY = 5
KEP_MEAN_ANOMALY = 6
KEP_SIZE = 7

#: Below this eccentricity the orbit is treated as circular (argument of pericentre := 0).
ECCENTRICITY_TOLERANCE = 1.0e-11
#: Below this sin(i) (or sin(pi - i)) the orbit is treated as equatorial (RAAN := 0).
INCLINATION_TOLERANCE = 1.0e-11


class KeplerElements(NamedTuple):
    """Classical orbital elements; SI units and radians (see the module docstring for ranges)."""

    semi_major_axis: float  # [m]
    eccentricity: float  # [-]
    inclination: float  # [rad]
    raan: float  # [rad]
    arg_pericentre: float  # [rad]
    true_anomaly: float  # [rad]
    mean_anomaly: float  # [rad]


@njit(cache=True)
def circular_speed(radius, mu=MU_EARTH):
    """Circular orbital speed sqrt(mu / r) [m/s] at ``radius`` [m]."""
    return math.sqrt(mu / radius)


@njit(cache=True)
def mean_motion(semi_major_axis, mu=MU_EARTH):
    """Mean motion n = sqrt(mu / a^3) [rad/s] (eq 3.3 corrected) of an elliptic orbit."""
    return math.sqrt(mu / (semi_major_axis * semi_major_axis * semi_major_axis))


@njit(cache=True)
def mean_anomaly_from_true(true_anomaly, eccentricity):
    """Mean anomaly [rad] from true anomaly [rad] (elliptic: wrapped to [0, 2 pi); see module docstring)."""
    e = eccentricity
    nu = true_anomaly
    if e < 1.0:
        ecc_anomaly = math.atan2(math.sqrt(1.0 - e * e) * math.sin(nu), e + math.cos(nu))
        return wrap_two_pi(ecc_anomaly - e * math.sin(ecc_anomaly))
    nu = wrap_two_pi(nu + math.pi) - math.pi  # (-pi, pi): the branch that can lie on the conic
    if e > 1.0:
        hyp_anomaly = 2.0 * math.atanh(math.sqrt((e - 1.0) / (e + 1.0)) * math.tan(0.5 * nu))
        return e * math.sinh(hyp_anomaly) - hyp_anomaly
    d = math.tan(0.5 * nu)
    return d + d * d * d / 3.0


@njit(cache=True)
def true_anomaly_from_mean(mean_anomaly, eccentricity):
    """True anomaly in [0, 2 pi) from mean anomaly, elliptic orbits only (Newton on Kepler's equation)."""
    e = eccentricity
    m = wrap_two_pi(mean_anomaly)
    ecc_anomaly = m if e < 0.8 else math.pi
    for _ in range(50):
        f = ecc_anomaly - e * math.sin(ecc_anomaly) - m
        step = f / (1.0 - e * math.cos(ecc_anomaly))
        ecc_anomaly -= step
        if abs(step) < 1.0e-15:
            break
    half = 0.5 * ecc_anomaly
    nu = 2.0 * math.atan2(math.sqrt(1.0 + e) * math.sin(half), math.sqrt(1.0 - e) * math.cos(half))
    return wrap_two_pi(nu)


@njit(cache=True)
def cartesian_to_kepler_kernel(r, v, mu, out):
    """Fill out[0:KEP_SIZE] with the Kepler elements of inertial position r [m], velocity v [m/s]."""
    r_norm = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    rv = r[0] * v[0] + r[1] * v[1] + r[2] * v[2]
    h = cross3(r, v)
    h_norm = math.sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2])
    h_hat = np.zeros(3)
    if h_norm > 0.0:
        for k in range(3):
            h_hat[k] = h[k] / h_norm
    else:  # rectilinear motion: no orbital plane, treat as prograde equatorial
        h_hat[2] = 1.0

    # semi-major axis from the vis-viva equation
    inv_a = 2.0 / r_norm - v2 / mu
    semi_major_axis = 1.0 / inv_a if inv_a != 0.0 else math.inf

    e_vec = np.empty(3)
    for k in range(3):
        e_vec[k] = ((v2 - mu / r_norm) * r[k] - rv * v[k]) / mu
    e = math.sqrt(e_vec[0] * e_vec[0] + e_vec[1] * e_vec[1] + e_vec[2] * e_vec[2])

    sin_i = math.sqrt(h_hat[0] * h_hat[0] + h_hat[1] * h_hat[1])
    inclination = math.atan2(sin_i, h_hat[2])

    # node line (unit vector) and the in-plane axis 90 deg ahead of it
    node = np.zeros(3)
    if sin_i < INCLINATION_TOLERANCE:
        raan = 0.0
        node[0] = 1.0
    else:
        node[0] = -h_hat[1] / sin_i
        node[1] = h_hat[0] / sin_i
        raan = wrap_two_pi(math.atan2(node[1], node[0]))
    ahead = cross3(h_hat, node)

    arg_latitude = math.atan2(
        r[0] * ahead[0] + r[1] * ahead[1] + r[2] * ahead[2],
        r[0] * node[0] + r[1] * node[1] + r[2] * node[2],
    )
    if e < ECCENTRICITY_TOLERANCE:
        arg_pericentre = 0.0
    else:
        arg_pericentre = wrap_two_pi(
            math.atan2(
                e_vec[0] * ahead[0] + e_vec[1] * ahead[1] + e_vec[2] * ahead[2],
                e_vec[0] * node[0] + e_vec[1] * node[1] + e_vec[2] * node[2],
            )
        )
    true_anomaly = wrap_two_pi(arg_latitude - arg_pericentre)

    out[KEP_SEMI_MAJOR_AXIS] = semi_major_axis
    out[KEP_ECCENTRICITY] = e
    out[KEP_INCLINATION] = inclination
    out[KEP_RAAN] = raan
    out[KEP_ARG_PERICENTRE] = arg_pericentre
    out[KEP_TRUE_ANOMALY] = true_anomaly
    out[KEP_MEAN_ANOMALY] = mean_anomaly_from_true(true_anomaly, e)


@njit(cache=True)
def cartesian_to_kepler_array(r, v, mu=MU_EARTH):
    """Kepler elements (new array, ``KEP_*`` layout) of inertial position r [m] and velocity v [m/s]."""
    out = np.empty(KEP_SIZE)
    cartesian_to_kepler_kernel(r, v, mu, out)
    return out


@njit(cache=True)
def C_I_perifocal(inclination, raan, arg_pericentre):
    """Perifocal (x to pericentre, z along h) to inertial frame: C_z(-Omega) C_x(-i) C_z(-omega)."""
    return mat3_mul(mat3_mul(C_z(-raan), C_x(-inclination)), C_z(-arg_pericentre))


@njit(cache=True)
def kepler_to_cartesian_kernel(semi_major_axis, eccentricity, inclination, raan, arg_pericentre, true_anomaly, mu):
    """Inertial position [m] and velocity [m/s] from Kepler elements (e != 1; a < 0 for hyperbolae)."""
    e = eccentricity
    p = semi_major_axis * (1.0 - e * e)
    cos_nu = math.cos(true_anomaly)
    sin_nu = math.sin(true_anomaly)
    radius = p / (1.0 + e * cos_nu)
    speed_scale = math.sqrt(mu / p)
    r_pf = np.array([radius * cos_nu, radius * sin_nu, 0.0])
    v_pf = np.array([-speed_scale * sin_nu, speed_scale * (e + cos_nu), 0.0])
    rot = C_I_perifocal(inclination, raan, arg_pericentre)
    return mat3_vec(rot, r_pf), mat3_vec(rot, v_pf)


# ---------------------------------------------------------------- friendly wrappers


def _vector3(value, name):
    arr = np.ascontiguousarray(value, dtype=float)
    if arr.shape != (3,):
        raise ValueError(f"{name} must be a 3-vector, got shape {arr.shape}")
    return arr


def kepler_elements(position_I, velocity_I, mu=MU_EARTH) -> KeplerElements:
    """Kepler elements of an inertial state (position [m], velocity [m/s])."""
    r = _vector3(position_I, "position_I")
    v = _vector3(velocity_I, "velocity_I")
    return KeplerElements(*(float(x) for x in cartesian_to_kepler_array(r, v, float(mu))))


def cartesian_state(elements: KeplerElements, mu=MU_EARTH):
    """Inertial (position [m], velocity [m/s]) of a :class:`KeplerElements` (its mean anomaly is ignored)."""
    r, v = kepler_to_cartesian_kernel(
        float(elements.semi_major_axis),
        float(elements.eccentricity),
        float(elements.inclination),
        float(elements.raan),
        float(elements.arg_pericentre),
        float(elements.true_anomaly),
        float(mu),
    )
    return r, v
