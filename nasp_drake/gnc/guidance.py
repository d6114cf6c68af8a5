"""Guidance laws (thesis section 6.2.1): speed limit, throttle INDI, angle-of-attack INDI, bank NDI.

All kernels take floats in SI units and radians. The trajectory frame TG has x along the ground
velocity, z down in the vertical plane, y to the right; F_V, F_gamma (positive up) and F_chi
(positive right) are the components of the total force, gravity included, as in eq 6.12.
"""

import math


from ..runtime.jit import kernel

from ..model.vehicle.heating import CHAPMAN_C_SI


@kernel
def max_speed(density, dynamic_pressure_limit, heat_flux_limit, nose_radius):
    """Largest airspeed within the dynamic-pressure (eq 6.10) and heat-flux (eq 6.11) limits [m/s].

    Eq 6.11 inverted consistently with Chapman's relation (eq 4.25, q = c*/sqrt(R_N) sqrt(rho) V^3):
    V = (Q_c sqrt(R_N) / (c* sqrt(rho)))^(1/3); the thesis prints rho where sqrt(rho) belongs.
    """
    rho = max(density, 1e-300)
    v_q = math.sqrt(2.0 * dynamic_pressure_limit / rho)
    v_heat = (heat_flux_limit * math.sqrt(nose_radius) / (CHAPMAN_C_SI * math.sqrt(rho))) ** (1.0 / 3.0)
    return min(v_q, v_heat)


@kernel
def velocity_virtual_control(speed, speed_max, gain, cap):
    """nu_V = K_V (V_max - V) (eq 6.9), at most ``cap`` (9.2 m/s^2 for the 1 g0 axial limit, section 6.2.1)."""
    return min(gain * (speed_max - speed), cap)


@kernel
def trajectory_rates(f_v, f_gamma, f_chi, mass, speed, gamma, chi, radius, latitude, omega):
    """(dV/dt, dgamma/dt, dchi/dt) of the ground velocity over a rotating spherical Earth (eq 6.12, Mooij 1994).

    Eq 6.12a as printed has omega where omega^2 belongs (the centripetal term); omega^2 is used.
    """
    return trajectory_rates_trig(f_v, f_gamma, f_chi, mass, speed, math.cos(gamma), math.sin(gamma), math.cos(chi),
                                 math.sin(chi), math.tan(gamma), radius, math.cos(latitude), math.sin(latitude),
                                 math.tan(latitude), omega)


@kernel
def trajectory_rates_trig(f_v, f_gamma, f_chi, mass, speed, cg, sg, cc, sc, tan_gamma, radius, cd, sd, tan_latitude,
                          omega):
    """:func:`trajectory_rates` given the cosine, sine and tangent of gamma, of chi (no tangent) and of the latitude
    (the G&C chain's share of one instant's trigonometry)."""
    v = max(speed, 1e-6)
    cg_safe = cg if abs(cg) > 1e-6 else 1e-6
    vdot = f_v / mass + omega * omega * radius * cd * (sg * cd - cg * sd * cc)
    gdot = (f_gamma / (mass * v) + 2.0 * omega * cd * sc + v / radius * cg
            + omega * omega * radius / v * cd * (cd * cg + sg * sd * cc))
    cdot = (f_chi / (mass * v * cg_safe) + 2.0 * omega * (sd - cd * tan_gamma * cc)
            + v / radius * cg * tan_latitude * sc + omega * omega * radius / (v * cg_safe) * cd * sd * sc)
    return vdot, gdot, cdot


@kernel
def throttle_indi(phi0, nu_v, vdot0, dct_dphi, dynamic_pressure, mass, elevation, alpha, phi_max):
    """Equivalence ratio by INDI, eqs 6.19a-6.22a, clamped to [0, phi_max].

    dG_V/dphi = q/m C_T,phi (cos eps cos alpha - sin eps sin alpha) (eq 6.20a, C_T in m^2).
    With no control effectiveness (engine table flat, q = 0) the previous value is kept.
    """
    return throttle_indi_trig(phi0, nu_v, vdot0, dct_dphi, dynamic_pressure, mass, math.cos(elevation),
                              math.sin(elevation), math.cos(alpha), math.sin(alpha), phi_max)


@kernel
def throttle_indi_trig(phi0, nu_v, vdot0, dct_dphi, dynamic_pressure, mass, cos_elevation, sin_elevation, cos_alpha,
                       sin_alpha, phi_max):
    """:func:`throttle_indi` given the cosines and sines of the thrust elevation and alpha."""
    g = dynamic_pressure / mass * dct_dphi * (cos_elevation * cos_alpha - sin_elevation * sin_alpha)
    phi = phi0
    if abs(g) > 1e-12:
        phi = phi0 + (nu_v - vdot0) / g
    return min(max(phi, 0.0), phi_max)


@kernel
def alpha_indi(alpha, nu_gamma, gammadot0, cl_alpha, dynamic_pressure, s_ref, mass, speed, bank, alpha_min, alpha_max):
    """Commanded angle of attack by INDI, eqs 6.19b-6.22b: alpha + (nu_gamma - gammadot0) / (q S CL_alpha cos(bank) / (m V)).

    Clamped to [alpha_min, alpha_max] (the tabulated range, Table 4.4). Without lift effectiveness
    the current angle is commanded.
    """
    return alpha_indi_trig(alpha, nu_gamma, gammadot0, cl_alpha, dynamic_pressure, s_ref, mass, speed, math.cos(bank),
                           alpha_min, alpha_max)


@kernel
def alpha_indi_trig(alpha, nu_gamma, gammadot0, cl_alpha, dynamic_pressure, s_ref, mass, speed, cos_bank, alpha_min,
                    alpha_max):
    """:func:`alpha_indi` given the cosine of the bank."""
    g = dynamic_pressure * s_ref * cl_alpha * cos_bank / (mass * max(speed, 1e-6))
    cmd = alpha
    if abs(g) > 1e-12:
        cmd = alpha + (nu_gamma - gammadot0) / g
    return min(max(cmd, alpha_min), alpha_max)


@kernel
def bank_ndi(lift, side, bank, mass, speed, gamma, chi, radius, latitude, gravity, nu_gamma, nu_chi, nu_gamma_weight):
    """Commanded bank angle by NDI (eqs 6.14-6.16 with the 0.01 weight of eq 6.48).

    ``lift`` and ``side`` are the non-gravitational forces along -z and y of the aerodynamic
    frame at zero bank (lift-like and side-like, thrust included); ``gravity`` the magnitude of
    the radial gravitational acceleration. With positive bank = right wing down (frames
    docstring), the force balance of eq 6.12 gives

        lift sin(bank) = m V cos(gamma) nu_chi - m V^2/r cos^2(gamma) tan(lat) sin(chi) - side cos(bank_now)
        lift cos(bank) = w m V nu_gamma + m g cos(gamma) - m V^2/r cos(gamma) + side sin(bank_now)

    The bank is kept within (-90, 90) deg (never inverted): bank = arctan(sign(lift) first / |second|).
    For positive lift and an upward demand this is the arctan of eq 6.16/6.48. Using sign(lift)
    fixes the thesis's known weak spot: with alpha (and so the lift) negative its law banks the
    wrong way; here the horizontal force then still turns the vehicle towards the commanded
    heading. The printed eq 6.48 has the signs of its nu_gamma and centripetal terms reversed
    with respect to this balance (and writes the side force with C_S = -C_Y).
    """
    return bank_ndi_trig(lift, side, math.cos(bank), math.sin(bank), mass, speed, math.cos(gamma), math.sin(chi),
                         radius, math.tan(latitude), gravity, nu_gamma, nu_chi, nu_gamma_weight)


@kernel
def bank_ndi_trig(lift, side, cos_bank, sin_bank, mass, speed, cg, sin_chi, radius, tan_latitude, gravity, nu_gamma,
                  nu_chi, nu_gamma_weight):
    """:func:`bank_ndi` given the trigonometry of the bank, gamma, chi and the latitude."""
    v = max(speed, 1e-6)
    horizontal = (mass * v * cg * nu_chi - mass * v * v / radius * cg * cg * tan_latitude * sin_chi
                  - side * cos_bank)
    vertical = (nu_gamma_weight * mass * v * nu_gamma + mass * gravity * cg - mass * v * v / radius * cg
                + side * sin_bank)
    sign = 1.0 if lift >= 0.0 else -1.0
    return math.atan2(sign * horizontal, abs(vertical))


@kernel
def wrap_angle(angle):
    """Angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi
