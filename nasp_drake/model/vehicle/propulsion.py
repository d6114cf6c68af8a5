"""Air-breathing propulsion of the winged-cone vehicle (thesis section 4.2.2, TM-102610 Figs 34-35).

The TM defines the thrust coefficient as C_T = thrust / q (unit ft^2, converted to m^2 in
tables/CT.csv), so T = C_T(M, q, phi) q, which is thesis eq 4.22 (T = C_T 1/2 rho V^2).
The fuel flow is T / (Isp g0) (eq 4.23) with Isp(M, q, phi) from Fig 35; no fuel flows at a
non-positive equivalence ratio or thrust.

Thrust acts along x_P, vectored by the elevation angle eps through C_B_P (eq 3.17, azimuth 0):
F_B = T [cos eps, 0, -sin eps]. The centre of thrust lies on the x_B axis a distance
``cot_aft_of_mrc`` aft of the moment reference centre (19.1 m, thesis 4.2.2 after Mooij 1998),
the c.g. x_cg aft of it, so r_cg->cot = [x_cg - cot_aft_of_mrc, 0, 0] and M = r x F (eqs 3.30, 4.24).
"""

import numpy as np
from numba.extending import register_jitable

from ...runtime.jit import flat_kernel, kernel

from ..environment.earth import G0
from .bundle import EN_CT, engine_value, isp_value


@flat_kernel
def engine_thrust_and_mass_flow(veh, point, mach, dynamic_pressure, equivalence_ratio):
    """(thrust [N], fuel mass flow [kg/s]) from C_T and Isp of the vehicle bundle (eqs 4.22-4.23)."""
    ct = engine_value(veh, point, EN_CT, mach, dynamic_pressure, equivalence_ratio)
    thrust = ct * dynamic_pressure
    if equivalence_ratio <= 0.0 or thrust <= 0.0:
        return thrust, 0.0
    isp = isp_value(veh, point, mach, dynamic_pressure, equivalence_ratio)
    if isp <= 0.0:
        return thrust, 0.0
    return thrust, thrust / (isp * G0)




@kernel
def thrust_force_moment(thrust, elevation, x_cg, cot_aft_of_mrc, force_B, moment_B):
    """Body-axis thrust force [N] (C_B_P of eq 3.17) and its moment about the c.g. [N m] (eq 4.24)."""
    f0, f1, f2, m0, m1, m2 = thrust_force_moment_scalar(thrust, elevation, x_cg, cot_aft_of_mrc)
    force_B[0], force_B[1], force_B[2] = f0, f1, f2
    moment_B[0], moment_B[1], moment_B[2] = m0, m1, m2


@register_jitable
def thrust_force_moment_scalar(thrust, elevation, x_cg, cot_aft_of_mrc):
    """:func:`thrust_force_moment` as a tuple (F_B x, y, z [N], M_B x, y, z [N m]) without arrays."""
    return thrust_force_moment_trig(thrust, np.cos(elevation), np.sin(elevation), x_cg, cot_aft_of_mrc)


@register_jitable
def thrust_force_moment_trig(thrust, cos_elevation, sin_elevation, x_cg, cot_aft_of_mrc):
    """:func:`thrust_force_moment_scalar` given the cosine and sine of the elevation."""
    f0 = thrust * cos_elevation
    f1 = 0.0
    f2 = -thrust * sin_elevation
    lever = x_cg - cot_aft_of_mrc  # x of the centre of thrust relative to the c.g. (x forward)
    return f0, f1, f2, 0.0, -lever * f2, lever * f1
