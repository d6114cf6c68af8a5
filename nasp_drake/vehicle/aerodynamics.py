"""Aerodynamic coefficients, forces and moments of the winged-cone vehicle (thesis section 4.2.1).

Coefficient build-up, eq 4.21, from the TM-102610 tables of a :class:`~nasp_drake.vehicle.tables.TableBank`::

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
from numba import njit

from ..mission import CANARD_CUTOFF_MACH
from .tables import bank_lookup, table_ids

# indices into the table-id vector ``tid`` (see aero_table_ids)
(K_CD_BASIC, K_CL_BASIC, K_CM_BASIC, K_CY_BETA, K_CL_BETA, K_CN_BETA, K_CL_P, K_CL_R, K_CM_Q, K_CN_P, K_CN_R,
 K_CD_EL, K_CY_EL, K_CL_EL, K_ROLL_EL, K_CM_EL, K_CN_EL,
 K_CD_ER, K_CY_ER, K_CL_ER, K_ROLL_ER, K_CM_ER, K_CN_ER,
 K_CD_RU, K_CY_RU, K_ROLL_RU, K_CM_RU, K_CN_RU,
 K_CD_CA, K_CL_CA, K_CM_CA) = range(31)

AERO_TABLES = (
    "CD_basic", "CL_basic", "Cm_basic", "CY_beta", "Cl_beta", "Cn_beta", "Cl_p", "Cl_r", "Cm_q", "Cn_p", "Cn_r",
    "CD_elevon_left", "CY_elevon_left", "CL_elevon_left", "Cl_elevon_left", "Cm_elevon_left", "Cn_elevon_left",
    "CD_elevon_right", "CY_elevon_right", "CL_elevon_right", "Cl_elevon_right", "Cm_elevon_right", "Cn_elevon_right",
    "CD_rudder", "CY_rudder", "Cl_rudder", "Cm_rudder", "Cn_rudder",
    "CD_canard", "CL_canard", "Cm_canard",
)

#: Mach number above which the canard contribution is removed (thesis 4.2.1)
CANARD_MACH_LIMIT = CANARD_CUTOFF_MACH

# coefficient vector layout
C_D, C_Y, C_L, C_ROLL, C_PITCH, C_YAW = range(6)


def aero_table_ids(bank) -> np.ndarray:
    """Bank ids of the aerodynamic tables in the K_* order used by the kernels."""
    return table_ids(bank, AERO_TABLES, "aerodynamic tables")


@njit(cache=True)
def aero_coefficients(meta, axes, limits, values, tid, mach, alpha, beta,
                      elevon_left, elevon_right, rudder, canard, p_hat, q_hat, r_hat, out):
    """Total coefficients [CD, CY, CL, Cl, Cm, Cn] into out (eq 4.21). Angles in rad; p_hat = p b / 2V etc."""
    def lk(k, x0, x1, x2):
        return bank_lookup(meta, axes, limits, values, tid[k], x0, x1, x2)

    cd = lk(K_CD_BASIC, mach, alpha, 0.0) + lk(K_CD_EL, mach, elevon_left, alpha) \
        + lk(K_CD_ER, mach, elevon_right, alpha) + lk(K_CD_RU, mach, rudder, alpha)
    cl = lk(K_CL_BASIC, mach, alpha, 0.0) + lk(K_CL_EL, mach, elevon_left, alpha) + lk(K_CL_ER, mach, elevon_right, alpha)
    cm = lk(K_CM_BASIC, mach, alpha, 0.0) + lk(K_CM_EL, mach, elevon_left, alpha) \
        + lk(K_CM_ER, mach, elevon_right, alpha) + lk(K_CM_RU, mach, rudder, alpha) + lk(K_CM_Q, mach, alpha, 0.0) * q_hat
    if mach <= CANARD_MACH_LIMIT:
        cd += lk(K_CD_CA, mach, canard, alpha)
        cl += lk(K_CL_CA, mach, canard, alpha)
        cm += lk(K_CM_CA, mach, canard, alpha)
    cy = lk(K_CY_BETA, mach, alpha, 0.0) * beta + lk(K_CY_EL, mach, elevon_left, alpha) \
        + lk(K_CY_ER, mach, elevon_right, alpha) + lk(K_CY_RU, mach, rudder, alpha)
    croll = lk(K_CL_BETA, mach, alpha, 0.0) * beta + lk(K_ROLL_EL, mach, elevon_left, alpha) \
        + lk(K_ROLL_ER, mach, elevon_right, alpha) + lk(K_ROLL_RU, mach, rudder, alpha) \
        + lk(K_CL_P, mach, alpha, 0.0) * p_hat + lk(K_CL_R, mach, alpha, 0.0) * r_hat
    cyaw = lk(K_CN_BETA, mach, alpha, 0.0) * beta + lk(K_CN_EL, mach, elevon_left, alpha) \
        + lk(K_CN_ER, mach, elevon_right, alpha) + lk(K_CN_RU, mach, rudder, alpha) \
        + lk(K_CN_P, mach, alpha, 0.0) * p_hat + lk(K_CN_R, mach, alpha, 0.0) * r_hat
    out[C_D] = cd
    out[C_Y] = cy
    out[C_L] = cl
    out[C_ROLL] = croll
    out[C_PITCH] = cm
    out[C_YAW] = cyaw


@njit(cache=True)
def aero_forces_moments(coefficients, dynamic_pressure, alpha, beta, s_ref, b_ref, c_ref, x_cg, force_B, moment_B):
    """Body-axis force [N] (eq 4.16 rotated by C_B_A) and moment about the c.g. [N m] (eqs 4.18-4.20)."""
    qs = dynamic_pressure * s_ref
    fa0 = -coefficients[C_D] * qs
    fa1 = coefficients[C_Y] * qs
    fa2 = -coefficients[C_L] * qs
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    # C_B_A = C_A_B^T with C_A_B of eq 3.18
    force_B[0] = ca * cb * fa0 - ca * sb * fa1 - sa * fa2
    force_B[1] = sb * fa0 + cb * fa1
    force_B[2] = sa * cb * fa0 - sa * sb * fa1 + ca * fa2
    # r_cg->mrc = [x_cg, 0, 0]:  r x F = [0, -x_cg F_z, x_cg F_y]
    moment_B[0] = qs * b_ref * coefficients[C_ROLL]
    moment_B[1] = qs * c_ref * coefficients[C_PITCH] - x_cg * force_B[2]
    moment_B[2] = qs * b_ref * coefficients[C_YAW] + x_cg * force_B[1]


@njit(cache=True)
def rcs_moments(rcs_coefficients, dynamic_pressure, s_ref, b_ref, c_ref, moment_B):
    """Reaction-control moments [N m] from moment coefficients (eq 6.47)."""
    qs = dynamic_pressure * s_ref
    moment_B[0] = qs * b_ref * rcs_coefficients[0]
    moment_B[1] = qs * c_ref * rcs_coefficients[1]
    moment_B[2] = qs * b_ref * rcs_coefficients[2]
