"""Aerodynamic coefficients, forces and moments of the winged-cone vehicle (thesis section 4.2.1).

Coefficient build-up, eq 4.21, from the TM-102610 tables of a :class:`~nasp_drake.model.vehicle.tables.TableBank`::

    CD = CD_basic + CD_el + CD_er + CD_rudder + CD_canard
    CY = CY_beta beta + CY_el + CY_er + CY_rudder
    CL = CL_basic + CL_el + CL_er + CL_canard
    Cl = Cl_beta beta + Cl_el + Cl_er + Cl_rudder + Cl_p p b/2V + Cl_r r b/2V
    Cm = Cm_basic + Cm_el + Cm_er + Cm_rudder + Cm_canard + Cm_q q c/2V
    Cn = Cn_beta beta + Cn_el + Cn_er + Cn_rudder + Cn_p p b/2V + Cn_r r b/2V

The canard terms are dropped above Mach 0.9 (the canard is retracted, TM p. 6; thesis 4.2.1).
Sideslip derivatives are per radian (TM symbol list: beta in rad).

Forces, eq 4.16, in the aerodynamic frame A (x_A along the air-relative velocity, z_A in the
vehicle's symmetry plane, down): F_A = q S [-CD, CY, -CL]. The thesis writes the side force
as -S with C_S; the TM's C_Y is positive along +y, so C_S = -C_Y and F_A,y = +C_Y q S here.
Moments, eqs 4.18-4.20: the TM's moment coefficients are about the moment reference centre
(mrc); the c.g. lies x_cg aft of it (TM Fig 33, positive aft), so about the c.g.
M_B = q S [b Cl, c Cm, b Cn] + r_cg->mrc x F_B with r_cg->mrc = [x_cg, 0, 0] in body axes
(x forward). The thesis keeps only the pitch part of the cross product; the yaw part from the
side force is kept here (it is the same lever arm).
"""

import numpy as np
from numba.extending import register_jitable

from ...runtime.jit import flat_kernel, kernel

from ..mission import CANARD_CUTOFF_MACH
from .bundle import (BASIC_CD, BASIC_CL, BASIC_CM, BASIC_CM_Q, BASIC_CN_BETA, BASIC_CN_P, BASIC_CN_R, BASIC_CROLL_BETA, BASIC_CROLL_P, BASIC_CROLL_R,
                     BASIC_CY_BETA, CA_CD, CA_CL, CA_CM, S_ELEVON_LEFT, S_ELEVON_RIGHT, S_RUDDER, SC_CD, SC_CL, SC_CM,
                     SC_CN, SC_CROLL, SC_CY, basic_value, canard_value, point_locate, point_locate_canard,
                     surface_value)
from .layout import (COEFF_DRAG, COEFF_LIFT, COEFF_PITCH, COEFF_ROLL, COEFF_SIDE_FORCE, COEFF_YAW,
                     L_COEFF)

#: Mach number above which the canard contribution is removed (thesis 4.2.1)
CANARD_MACH_LIMIT = CANARD_CUTOFF_MACH

@kernel
def aero_partial_coefficients(veh, point, mach, alpha, beta, elevon_left, elevon_right, rudder, p_hat, q_hat, r_hat):
    """Eq 4.21 without the canard terms into point.partial (layout.COEFFICIENT order); locates the point first.

    Angles in rad; p_hat = p b / 2V etc. The sums are those of the per-table build-up, term by term.
    """
    point_locate(veh, point, mach, alpha, elevon_left, elevon_right, rudder)
    aero_partial_sums(veh, point, beta, p_hat, q_hat, r_hat)


@kernel
def aero_partial_sums(veh, point, beta, p_hat, q_hat, r_hat):
    """The sums of :func:`aero_partial_coefficients` at the point's located coordinates, into point.partial."""
    el, er, ru = S_ELEVON_LEFT, S_ELEVON_RIGHT, S_RUDDER
    cd = basic_value(veh, point, BASIC_CD) + surface_value(veh, point, el, SC_CD) \
        + surface_value(veh, point, er, SC_CD) + surface_value(veh, point, ru, SC_CD)
    cl = basic_value(veh, point, BASIC_CL) + surface_value(veh, point, el, SC_CL) + surface_value(veh, point, er, SC_CL)
    cm = basic_value(veh, point, BASIC_CM) + surface_value(veh, point, el, SC_CM) \
        + surface_value(veh, point, er, SC_CM) + surface_value(veh, point, ru, SC_CM) \
        + basic_value(veh, point, BASIC_CM_Q) * q_hat
    cy = basic_value(veh, point, BASIC_CY_BETA) * beta + surface_value(veh, point, el, SC_CY) \
        + surface_value(veh, point, er, SC_CY) + surface_value(veh, point, ru, SC_CY)
    croll = basic_value(veh, point, BASIC_CROLL_BETA) * beta + surface_value(veh, point, el, SC_CROLL) \
        + surface_value(veh, point, er, SC_CROLL) + surface_value(veh, point, ru, SC_CROLL) \
        + basic_value(veh, point, BASIC_CROLL_P) * p_hat + basic_value(veh, point, BASIC_CROLL_R) * r_hat
    cyaw = basic_value(veh, point, BASIC_CN_BETA) * beta + surface_value(veh, point, el, SC_CN) \
        + surface_value(veh, point, er, SC_CN) + surface_value(veh, point, ru, SC_CN) \
        + basic_value(veh, point, BASIC_CN_P) * p_hat + basic_value(veh, point, BASIC_CN_R) * r_hat
    partial = point.partial
    partial[COEFF_DRAG] = cd
    partial[COEFF_SIDE_FORCE] = cy
    partial[COEFF_LIFT] = cl
    partial[COEFF_ROLL] = croll
    partial[COEFF_PITCH] = cm
    partial[COEFF_YAW] = cyaw


@flat_kernel
def aero_total_coefficients(veh, point, mach, alpha, canard, loads):
    """Partial sums plus the canard terms (M <= 0.9) into loads[L_COEFF + COEFF_*] (eq 4.21)."""
    partial = point.partial
    cd, cl, cm = partial[COEFF_DRAG], partial[COEFF_LIFT], partial[COEFF_PITCH]
    if mach <= CANARD_MACH_LIMIT:
        point_locate_canard(veh, point, mach, canard, alpha)
        cd += canard_value(veh, point, CA_CD)
        cl += canard_value(veh, point, CA_CL)
        cm += canard_value(veh, point, CA_CM)
    loads[L_COEFF + COEFF_DRAG] = cd
    loads[L_COEFF + COEFF_SIDE_FORCE] = partial[COEFF_SIDE_FORCE]
    loads[L_COEFF + COEFF_LIFT] = cl
    loads[L_COEFF + COEFF_ROLL] = partial[COEFF_ROLL]
    loads[L_COEFF + COEFF_PITCH] = cm
    loads[L_COEFF + COEFF_YAW] = partial[COEFF_YAW]


@kernel
def aero_coefficients(veh, point, mach, alpha, beta, elevon_left, elevon_right, rudder, canard, p_hat, q_hat, r_hat,
                      out):
    """Total coefficients [CD, CY, CL, Cl, Cm, Cn] into out[0:6] (eq 4.21). Angles in rad; p_hat = p b / 2V etc."""
    aero_partial_coefficients(veh, point, mach, alpha, beta, elevon_left, elevon_right, rudder, p_hat, q_hat, r_hat)
    partial = point.partial
    for k in range(6):
        out[k] = partial[k]
    if mach <= CANARD_MACH_LIMIT:
        point_locate_canard(veh, point, mach, canard, alpha)
        out[COEFF_DRAG] += canard_value(veh, point, CA_CD)
        out[COEFF_LIFT] += canard_value(veh, point, CA_CL)
        out[COEFF_PITCH] += canard_value(veh, point, CA_CM)


@register_jitable
def aero_forces_moments_scalar(cd, cy, cl, croll, cm, cn, dynamic_pressure, alpha, beta, s_ref, b_ref, c_ref, x_cg):
    """:func:`aero_forces_moments` as a tuple (F_B x, y, z [N], M_B x, y, z [N m]) without arrays."""
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    return aero_forces_moments_trig(cd, cy, cl, croll, cm, cn, dynamic_pressure, ca, sa, cb, sb, s_ref, b_ref, c_ref,
                                    x_cg)


@register_jitable
def aero_forces_moments_trig(cd, cy, cl, croll, cm, cn, dynamic_pressure, ca, sa, cb, sb, s_ref, b_ref, c_ref, x_cg):
    """:func:`aero_forces_moments_scalar` given the cosines and sines of alpha (ca, sa) and beta (cb, sb)."""
    qs = dynamic_pressure * s_ref
    fa0 = -cd * qs
    fa1 = cy * qs
    fa2 = -cl * qs
    # C_B_A = C_A_B^T with C_A_B of eq 3.18
    f0 = ca * cb * fa0 - ca * sb * fa1 - sa * fa2
    f1 = sb * fa0 + cb * fa1
    f2 = sa * cb * fa0 - sa * sb * fa1 + ca * fa2
    # r_cg->mrc = [x_cg, 0, 0]:  r x F = [0, -x_cg F_z, x_cg F_y]
    return f0, f1, f2, qs * b_ref * croll, qs * c_ref * cm - x_cg * f2, qs * b_ref * cn + x_cg * f1


@kernel
def aero_forces_moments(coefficients, dynamic_pressure, alpha, beta, s_ref, b_ref, c_ref, x_cg, force_B, moment_B):
    """Body-axis force [N] (eq 4.16 rotated by C_B_A) and moment about the c.g. [N m] (eqs 4.18-4.20)."""
    f0, f1, f2, m0, m1, m2 = aero_forces_moments_scalar(
        coefficients[COEFF_DRAG], coefficients[COEFF_SIDE_FORCE], coefficients[COEFF_LIFT], coefficients[COEFF_ROLL], coefficients[COEFF_PITCH],
        coefficients[COEFF_YAW], dynamic_pressure, alpha, beta, s_ref, b_ref, c_ref, x_cg)
    force_B[0], force_B[1], force_B[2] = f0, f1, f2
    moment_B[0], moment_B[1], moment_B[2] = m0, m1, m2


@kernel
def rcs_moments(rcs_x, rcs_y, rcs_z, dynamic_pressure, s_ref, b_ref, c_ref):
    """Reaction-control moments [N m] about x, y, z from the moment coefficients (eq 6.47): q S [b, c, b] C."""
    qs = dynamic_pressure * s_ref
    return qs * b_ref * rcs_x, qs * c_ref * rcs_y, qs * b_ref * rcs_z
