"""Orbit insertion and orbit-accuracy kernels: a true circular insertion, apsides, node and plane errors.

The thesis's circularisation (eqs 5.22-5.23, :func:`..objectives.circularisation_kernel`) burns
along the inertial velocity to the circular speed: the flight-path angle at cut-off is kept, so a
vehicle that reaches the target altitude still climbing at gamma ends on an orbit with
e = |sin gamma| (a = r) and a perigee r (1 - |sin gamma|) - about 1 km altitude for gamma = 1.05 deg at
120 km. The kernels here measure what the users need instead:

* :func:`true_insertion_kernel`: the impulsive burn at the current position to the circular orbit
  of radius |r| in the current orbital plane (horizontal, prograde), with the thesis's propellant
  rules (rocket equation, eq 5.22; the eq 5.23 maximum Delta V if the propellant runs short);
* :func:`orbit_extremes`, :func:`apsis_altitudes`: pericentre and apocentre radii and altitudes;
* :func:`node_error`, :func:`inclination_error`: signed RAAN and inclination errors;
* :func:`plane_change_angle`: the angle between two orbital planes;
* :func:`plane_change_delta_v`, :func:`plane_change_propellant`, :func:`exact_orbit_payload`: what
  a satellite would spend to turn its plane onto the exact target plane (eqs 8.9-8.10) and the
  payload left on the exact target orbit.

Node change of the thesis (section 8.3, after Wakker 2015). Eq 8.9 gives the Delta V of an
in-orbit RAAN change on a circular orbit, Delta V = 2 V_1 sin i sin(Delta Omega / 2). It is exact:
for two planes of equal inclination i the plane change angle theta has sin(theta / 2) =
sin i sin(Delta Omega / 2) (:func:`plane_change_angle`), and the Delta V that turns a circular
velocity V by theta is 2 V sin(theta / 2); the general form used here takes theta between any two
planes (node and inclination error together). Eq 8.10 prints the propellant as
M_p = M_0 / exp(Delta V / (Isp g0)), which is the final mass M_f; the propellant it defines in
words, M_p = M_0 - M_f = M_0 (1 - exp(-Delta V / (Isp g0))), is implemented. The specific impulse
is 450 s, the value the thesis compares the space plane with: the node change is "on par with the
impulsive shot for a rocket engine with a specific impulse of 450 s" (section 8.3, Figure 8.26,
for a 5100 kg satellite).

Units: SI and radians throughout; no kernel takes or returns degrees. The kernels allocate no
arrays themselves (they write into the arrays passed); the Kepler elements come from
:func:`..model.orbit.cartesian_to_kepler_kernel`, which uses small temporaries.
"""

import math

from numba import njit

from ..model.environment.earth import G0, J2_EARTH, MU_EARTH, R_EARTH_MEAN, R_J2_REFERENCE
from ..model.environment.gravity import gravity_acceleration_xyz
from ..model.orbit import KEP_SIZE, cartesian_to_kepler_kernel
from ..model.frames import wrap_pi

#: Specific impulse of the insertion rocket [s] (section 5.3.2, after Mooij 1998).
INSERTION_SPECIFIC_IMPULSE = 465.0
#: Specific impulse of the satellite's node-change engine [s] (section 8.3, Figure 8.26).
NODE_CHANGE_SPECIFIC_IMPULSE = 450.0
#: A velocity whose horizontal part is below this fraction of its magnitude is treated as radial
#: (no orbital plane; :func:`true_insertion_kernel` then uses its fallback plane).
RADIAL_VELOCITY_TOLERANCE = 1.0e-12


# ---------------------------------------------------------------- kernels: the burns (eqs 5.22-5.23)


@njit(cache=True)
def mass_after_burn(mass, delta_v, specific_impulse, g0=G0):
    """Mass [kg] after an impulsive burn of |delta_v| [m/s] (eq 5.22): m exp(-|dV| / (Isp g0))."""
    return mass * math.exp(-abs(delta_v) / (specific_impulse * g0))


@njit(cache=True)
def maximum_delta_v(mass, empty_mass, specific_impulse, g0=G0):
    """Largest Delta V [m/s] the propellant above ``empty_mass`` allows (eq 5.23); 0 if none is left."""
    if mass <= empty_mass:
        return 0.0
    return specific_impulse * g0 * math.log(mass / empty_mass)


@njit(cache=True)
def circularisation_kernel(r_I, v_I, mass, empty_mass, specific_impulse, mu, g0, v_out, kepler_out):
    """The thesis's insertion: an impulsive burn along the inertial velocity to V_circ(|r|) (eqs 5.22-5.23).

    Fills v_out[0:3] with the inertial velocity after the burn [m/s] and kepler_out[0:KEP_SIZE]
    with its Kepler elements (``orbit.KEP_*`` layout). Returns
    (delta_v_required, delta_v_applied, mass_final, propellant_limited): the signed speed change
    to V_circ(|r|) [m/s], the signed change actually made [m/s] (the eq 5.23 maximum if the
    propellant runs out), the mass after the burn [kg] (at least ``empty_mass``, or the mass
    itself if already below it) and whether the propellant limited the burn.
    A zero velocity has no direction: no burn.
    """
    radius = math.sqrt(r_I[0] * r_I[0] + r_I[1] * r_I[1] + r_I[2] * r_I[2])
    speed = math.sqrt(v_I[0] * v_I[0] + v_I[1] * v_I[1] + v_I[2] * v_I[2])
    required = math.sqrt(mu / radius) - speed
    applied = required
    limited = False
    mass_final = mass_after_burn(mass, required, specific_impulse, g0)
    if required != 0.0 and mass_final < empty_mass:
        limited = True
        available = maximum_delta_v(mass, empty_mass, specific_impulse, g0)
        applied = math.copysign(available, required)
        mass_final = empty_mass if available > 0.0 else mass
    if speed > 0.0:
        scale = (speed + applied) / speed
    else:
        applied = 0.0
        mass_final = mass
        scale = 1.0
    for k in range(3):
        v_out[k] = v_I[k] * scale
    cartesian_to_kepler_kernel(r_I, v_out, mu, kepler_out)
    return required, applied, mass_final, limited


# ---------------------------------------------------------------- kernels: true insertion


@njit(cache=True)
def true_insertion_kernel(r_I, v_I, mass, empty_mass, specific_impulse, mu, g0, v_out, kepler_out):
    """Impulsive burn at r_I to the circular orbit of radius |r| in the current orbital plane.

    Target velocity v_c = sqrt(mu / |r|) t_hat, t_hat = (h x r) / |h x r|, h = r x v: horizontal,
    prograde, in the plane of r and v ((h x r) = |r|^2 v_h, v_h the horizontal part of v, which is
    how it is computed). Delta V_req = |v_c - v| (for a circular speed and flight-path angle gamma:
    2 V sin(gamma / 2)). Propellant by the rocket equation (eq 5.22): m_after = m exp(-dV / (Isp g0)).
    If m_after would be below ``empty_mass``, the burn is cut to the eq 5.23 maximum
    Isp g0 ln(m / m_empty), applied along (v_c - v) / |v_c - v|, and the mass ends at the empty
    mass; a vehicle already at or below the empty mass does not burn.

    Fills v_out[0:3] with the inertial velocity after the burn [m/s] and kepler_out[0:KEP_SIZE]
    with its Kepler elements (``orbit.KEP_*`` layout). Returns
    (delta_v_required, delta_v_applied, mass_after) [m/s, m/s, kg]; the burn was cut short by the
    propellant when delta_v_applied < delta_v_required.

    Degenerate input, never raising:

    * no horizontal velocity (|v_h| <= RADIAL_VELOCITY_TOLERANCE |v|: a purely radial or zero
      velocity, h = 0): there is no orbital plane. Every horizontal direction is at right angles
      to v, so Delta V_req = sqrt(V_circ^2 + |v|^2) and the propellant do not depend on the
      choice; only the plane is a convention. The fallback is the due-east direction
      Z x r / |Z x r| (the prograde plane of least inclination through r), or the inertial +Y
      axis when r lies on the Z axis;
    * |r| = 0, or a non-finite or infinite |r| or |v|: no circular orbit exists. No burn:
      v_out = v, mass_after = mass, delta_v_applied = 0, delta_v_required = NaN, and
      kepler_out is filled with NaN (the flag for the caller).
    """
    rx, ry, rz = r_I[0], r_I[1], r_I[2]
    vx, vy, vz = v_I[0], v_I[1], v_I[2]
    radius = math.sqrt(rx * rx + ry * ry + rz * rz)
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    if not (radius > 0.0 and radius < math.inf and speed < math.inf):
        for k in range(3):
            v_out[k] = v_I[k]
        for k in range(KEP_SIZE):
            kepler_out[k] = math.nan
        return math.nan, 0.0, mass

    # horizontal part of v: v_h = v - r (r . v) / |r|^2 = (h x r) / |r|^2
    radial = (rx * vx + ry * vy + rz * vz) / (radius * radius)
    tx = vx - radial * rx
    ty = vy - radial * ry
    tz = vz - radial * rz
    horizontal = math.sqrt(tx * tx + ty * ty + tz * tz)
    if not horizontal > RADIAL_VELOCITY_TOLERANCE * speed:  # radial or zero velocity: fallback plane
        equatorial = math.sqrt(rx * rx + ry * ry)
        if equatorial > RADIAL_VELOCITY_TOLERANCE * radius:  # due east, Z x r
            tx, ty, tz = -ry, rx, 0.0
            horizontal = equatorial
        else:  # r on the Z axis: the +Y axis
            tx, ty, tz = 0.0, 1.0, 0.0
            horizontal = 1.0

    v_circ = math.sqrt(mu / radius)
    scale = v_circ / horizontal
    dx = tx * scale - vx
    dy = ty * scale - vy
    dz = tz * scale - vz
    required = math.sqrt(dx * dx + dy * dy + dz * dz)

    applied = required
    mass_after = mass_after_burn(mass, required, specific_impulse, g0)
    if required > 0.0 and mass_after < empty_mass:
        applied = maximum_delta_v(mass, empty_mass, specific_impulse, g0)
        mass_after = empty_mass if applied > 0.0 else mass
    if applied == required:
        v_out[0] = tx * scale
        v_out[1] = ty * scale
        v_out[2] = tz * scale
    else:  # cut short along (v_c - v)
        fraction = applied / required
        v_out[0] = vx + fraction * dx
        v_out[1] = vy + fraction * dy
        v_out[2] = vz + fraction * dz
    cartesian_to_kepler_kernel(r_I, v_out, mu, kepler_out)
    return required, applied, mass_after


# ---------------------------------------------------------------- kernels: apsides


@njit(cache=True)
def orbit_extremes(a, e, mu=MU_EARTH):
    """(pericentre radius, apocentre radius) [m] of a conic: r_p = a (1 - e), r_a = a (1 + e).

    Elliptic (0 <= e < 1): both finite. Hyperbolic (e > 1, a < 0 as ``orbit`` gives it):
    r_p = a (1 - e) > 0, r_a = inf. Parabolic (e = 1, a = inf): r_a = inf and r_p = NaN, because a
    and e do not determine it (it is p / 2, p = h^2 / mu, from the state). ``mu`` is not needed by
    these formulas; it is accepted so that the call matches the other orbit kernels.
    """
    if e >= 1.0:
        if math.isinf(a):
            return math.nan, math.inf
        return a * (1.0 - e), math.inf
    return a * (1.0 - e), a * (1.0 + e)


@njit(cache=True)
def apsis_altitudes(a, e, mu=MU_EARTH, mean_radius=R_EARTH_MEAN):
    """(perigee altitude, apogee altitude) [m] over the mean sphere: r_p - R, r_a - R (:func:`orbit_extremes`).

    R = R_EARTH_MEAN (6371 km, the thesis's altitude reference); apogee altitude inf for e >= 1.
    """
    perigee, apogee = orbit_extremes(a, e, mu)
    return perigee - mean_radius, apogee - mean_radius


# ---------------------------------------------------------------- kernels: plane and node errors


@njit(cache=True)
def node_error(raan, target_raan):
    """Signed RAAN error [rad]: raan - target_raan wrapped into (-pi, pi] (a half-turn gives +pi).

    The opposite sign of the thesis's f_Omega numerator (eq 5.35), which is target - raan.
    """
    return -wrap_pi(target_raan - raan)


@njit(cache=True)
def inclination_error(inclination, target_inclination):
    """Signed inclination error [rad]: i - i_target (positive: more inclined than the target)."""
    return inclination - target_inclination


@njit(cache=True)
def plane_change_angle(i1, raan1, i2, raan2):
    """Angle theta in [0, pi] [rad] between the orbital planes (i1, Omega1) and (i2, Omega2) (their normals).

    Spherical trigonometry: cos theta = cos i1 cos i2 + sin i1 sin i2 cos(Omega2 - Omega1). Computed
    in the half-angle form that loses no digits at theta near 0 or pi:
    sin^2(theta/2) = sin^2((i1 - i2)/2) + sin i1 sin i2 sin^2(dOmega/2),
    cos^2(theta/2) = cos^2((i1 + i2)/2) + sin i1 sin i2 cos^2(dOmega/2),
    theta = 2 atan2(sqrt(S), sqrt(C)), each clipped at 0 (both terms are >= 0 for i in [0, pi]).
    Equal inclinations: sin(theta/2) = sin i sin(dOmega/2), so 2 V sin(theta/2) is eq 8.9; equal
    nodes: theta = |i1 - i2|. Symmetric in the two planes.
    """
    half_node = 0.5 * (raan2 - raan1)
    sin_half_node = math.sin(half_node)
    cos_half_node = math.cos(half_node)
    sin_half_di = math.sin(0.5 * (i1 - i2))
    cos_half_si = math.cos(0.5 * (i1 + i2))
    product = math.sin(i1) * math.sin(i2)
    s = sin_half_di * sin_half_di + product * sin_half_node * sin_half_node
    c = cos_half_si * cos_half_si + product * cos_half_node * cos_half_node
    return 2.0 * math.atan2(math.sqrt(max(s, 0.0)), math.sqrt(max(c, 0.0)))


# ---------------------------------------------------------------- kernels: payload on the exact orbit


@njit(cache=True)
def plane_change_delta_v(speed, theta):
    """Delta V [m/s] that turns a circular velocity of magnitude ``speed`` by theta: 2 V |sin(theta / 2)| (eq 8.9)."""
    return 2.0 * speed * abs(math.sin(0.5 * theta))


@njit(cache=True)
def plane_change_propellant(mass, delta_v, specific_impulse=NODE_CHANGE_SPECIFIC_IMPULSE, g0=G0):
    """Propellant [kg] of an impulsive burn of |delta_v| from ``mass`` (eq 8.10 as defined in words).

    M_p = M_0 - M_f = M_0 (1 - exp(-|dV| / (Isp g0))) (computed with expm1).
    """
    return -mass * math.expm1(-abs(delta_v) / (specific_impulse * g0))


@njit(cache=True)
def exact_orbit_payload(payload_kg, mass_after_insertion_kg, speed, theta,
                        specific_impulse=NODE_CHANGE_SPECIFIC_IMPULSE, g0=G0):
    """Payload [kg] on the exact target orbit: payload - m (1 - exp(-2 V |sin(theta/2)| / (Isp g0))).

    The plane error theta [rad] (:func:`plane_change_angle` of the achieved and the target plane)
    is removed by an impulsive burn of dV = 2 V |sin(theta / 2)| (eq 8.9) at orbital speed V [m/s]
    with Isp = 450 s (section 8.3) from the post-insertion mass m [kg]; its propellant (eq 8.10,
    :func:`plane_change_propellant`) is taken from the payload (eq 8.2). The result may be
    negative - the ascent cannot deliver anything to the exact orbit - and is returned as is:
    the caller decides.
    """
    delta_v = plane_change_delta_v(speed, theta)
    return payload_kg - plane_change_propellant(mass_after_insertion_kg, delta_v, specific_impulse, g0)


__all__ = [
    "NODE_CHANGE_SPECIFIC_IMPULSE",
    "RADIAL_VELOCITY_TOLERANCE",
    "apsis_altitudes",
    "exact_orbit_payload",
    "inclination_error",
    "node_error",
    "orbit_extremes",
    "plane_change_angle",
    "plane_change_delta_v",
    "plane_change_propellant",
    "true_insertion_kernel",
]


# ---------------------------------------------------------------- the target-altitude crossing inside the step


@njit(cache=True)
def target_altitude_crossing(r_I, v_I, target_radius, step, r_out, v_out, mu=MU_EARTH, j2=J2_EARTH,
                             r_ref=R_J2_REFERENCE):
    """The state at |r| = ``target_radius``, found back from the end of the RK4 step that crossed it.

    The ascent ends at the first step end above the target altitude, up to one step (``step`` [s]) past the
    crossing. Back from that state by tau: r(tau) = r - v tau + g tau^2 / 2, v(tau) = v - g tau (a second-order
    Taylor step with the J2 gravity of the step's end: the vehicle coasts, its engine is cut below the target
    altitude, and at 120 km the drag acceleration is below 1e-6 m/s^2), tau by Newton's method on
    |r(tau)| = target_radius from tau = (|r| - target_radius) / rdot, clipped to [0, step]. Writes the crossing
    state into r_out, v_out and returns tau [s], the time from the crossing to the step's end.
    """
    gx, gy, gz = gravity_acceleration_xyz(r_I[0], r_I[1], r_I[2], mu, j2, r_ref)
    radius = math.sqrt(r_I[0] * r_I[0] + r_I[1] * r_I[1] + r_I[2] * r_I[2])
    rdot = (r_I[0] * v_I[0] + r_I[1] * v_I[1] + r_I[2] * v_I[2]) / radius
    tau = 0.0
    if rdot > 0.0 and radius > target_radius:
        tau = (radius - target_radius) / rdot
        for _ in range(3):
            x = r_I[0] - v_I[0] * tau + 0.5 * gx * tau * tau
            y = r_I[1] - v_I[1] * tau + 0.5 * gy * tau * tau
            z = r_I[2] - v_I[2] * tau + 0.5 * gz * tau * tau
            rt = math.sqrt(x * x + y * y + z * z)
            drdt = (x * (gx * tau - v_I[0]) + y * (gy * tau - v_I[1]) + z * (gz * tau - v_I[2])) / rt
            if drdt == 0.0:
                break
            tau -= (rt - target_radius) / drdt
        tau = min(max(tau, 0.0), step)
    r_out[0] = r_I[0] - v_I[0] * tau + 0.5 * gx * tau * tau
    r_out[1] = r_I[1] - v_I[1] * tau + 0.5 * gy * tau * tau
    r_out[2] = r_I[2] - v_I[2] * tau + 0.5 * gz * tau * tau
    v_out[0] = v_I[0] - gx * tau
    v_out[1] = v_I[1] - gy * tau
    v_out[2] = v_I[2] - gz * tau
    return tau
