"""Flight loads: dynamic pressure (eq 4.17), stagnation heat flux (Chapman, eq 4.25), axial load factor.

Chapman's laminar stagnation-point relation as used by the thesis (after Hankey 1988),
q_c = c* / sqrt(R_N) sqrt(rho) V^3, holds with c* = 18 for V in km/s, rho in kg/m^3 and R_N in m,
and then gives W/cm^2. In SI: q_c [W/m^2] = 1e4 * 18 / sqrt(R_N) * sqrt(rho) * (V / 1000)^3
= 1.8e-4 / sqrt(R_N) * sqrt(rho) V^3. The thesis limit 8000 kW/m^2 is 800 W/cm^2.

The axial load factor is the body-x component of the non-gravitational specific force
(aerodynamic + thrust) in units of g0, the quantity the thesis limits to 1 g0 (Mooij 1998).
"""

import numpy as np

from ...runtime.jit import kernel

from ..environment.earth import G0

#: c* of eq 4.25 in SI: 18 (W/cm^2, km/s) -> 18 * 1e4 / 1000^3 (W/m^2, m/s)
CHAPMAN_C_SI = 18.0 * 1.0e4 / 1.0e9


@kernel
def dynamic_pressure(density, airspeed):
    """q = rho V^2 / 2 [Pa] (eq 4.17)."""
    return 0.5 * density * airspeed * airspeed


@kernel
def stagnation_heat_flux(density, airspeed, nose_radius):
    """Laminar stagnation heat flux [W/m^2] (eq 4.25, c* = 18 in W/cm^2 km/s units)."""
    return CHAPMAN_C_SI / np.sqrt(nose_radius) * np.sqrt(density) * airspeed ** 3


@kernel
def axial_load_factor(force_x_body_non_gravitational, mass):
    """Body-x specific force of aerodynamics and thrust [g0]."""
    return force_x_body_non_gravitational / (mass * G0)
