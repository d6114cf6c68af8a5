"""What a launch-window extension costs, against a satellite changing its node in orbit (thesis 8.4).

A launch delayed by t0 finds the launch site rotated by omega_E t0 about the Earth's axis, so the
orbit the nominal ascent reaches has its node (RAAN) shifted by the same angle. The space plane
cancels the shift by banking during the ascent (heading guidance with a deviation in
inclination); a satellite delivered into the shifted orbit would instead have to turn its
orbital plane about the polar axis.

- eq 8.9 (Wakker 2015, circular orbit): Delta V = 2 V_1 sin(i) sin(Delta Omega / 2);
- eq 8.10, the rocket equation for the propellant: M_p = M_0 (1 - exp(-Delta V / (Isp g0))).
  The thesis prints M_p = M_0 / exp(Delta V / (Isp g0)), which is the final mass M_f, not M_p.
"""

from __future__ import annotations

import math

from .environment.earth import G0, MU_EARTH, OMEGA_EARTH, R_EARTH_MEAN

#: satellite mass of thesis Fig 8.26 [kg] (the payload the plane delivers without a node change)
SATELLITE_MASS_KG = 5100.0
#: specific impulses drawn in thesis Fig 8.26 [s]: a cold-gas/monopropellant, storable bipropellant, cryogenic
FIG_8_26_SPECIFIC_IMPULSES_S = (300.0, 450.0)


def node_shift_for_launch_time(launch_time_s: float, omega_earth: float = OMEGA_EARTH) -> float:
    """Node shift [rad] that a launch delayed by ``launch_time_s`` must cancel: omega_E t0 (15.04 deg/h)."""
    if not math.isfinite(launch_time_s):
        raise ValueError(f"launch time must be finite, got {launch_time_s}")
    return omega_earth * launch_time_s


def circular_speed(altitude_m: float, mu: float = MU_EARTH, r_earth: float = R_EARTH_MEAN) -> float:
    """sqrt(mu / r) at ``altitude_m`` above the mean sphere [m/s]."""
    return math.sqrt(mu / (r_earth + altitude_m))


def node_change_delta_v(speed_ms: float, inclination_rad: float, delta_raan_rad: float) -> float:
    """Impulsive Delta V [m/s] of a node change in a circular orbit, eq 8.9 (size, any sign of Delta Omega)."""
    if speed_ms < 0.0:
        raise ValueError(f"orbital speed must be non-negative, got {speed_ms}")
    return 2.0 * speed_ms * abs(math.sin(inclination_rad)) * abs(math.sin(0.5 * delta_raan_rad))


def propellant_for_delta_v(initial_mass_kg: float, delta_v_ms: float, specific_impulse_s: float,
                           g0: float = G0) -> float:
    """Propellant [kg] for ``delta_v_ms`` from ``initial_mass_kg``: eq 8.10 as the rocket equation gives it."""
    if specific_impulse_s <= 0.0:
        raise ValueError(f"specific impulse must be positive, got {specific_impulse_s} s")
    if initial_mass_kg < 0.0:
        raise ValueError(f"initial mass must be non-negative, got {initial_mass_kg} kg")
    return initial_mass_kg * (1.0 - math.exp(-abs(delta_v_ms) / (specific_impulse_s * g0)))


def satellite_node_change(launch_time_s: float, altitude_m: float = 120.0e3, inclination_rad: float = math.radians(45.0),
                          satellite_mass_kg: float = SATELLITE_MASS_KG,
                          specific_impulses_s=FIG_8_26_SPECIFIC_IMPULSES_S) -> dict:
    """The satellite side of thesis Fig 8.26 for one launch time: node shift, Delta V and propellant per Isp."""
    d_raan = node_shift_for_launch_time(launch_time_s)
    dv = node_change_delta_v(circular_speed(altitude_m), inclination_rad, d_raan)
    out = {"launch_time_s": float(launch_time_s), "node_shift_deg": math.degrees(d_raan),
           "satellite_delta_v_ms": dv}
    for isp in specific_impulses_s:
        out[f"satellite_propellant_isp{isp:g}_kg"] = propellant_for_delta_v(satellite_mass_kg, dv, isp)
    return out
