"""The logged trajectory: one documented row per logged step, the same for every simulation path.

Columns (SI, angles in degrees where the name says ``_deg``):

    t_s, altitude_m, latitude_deg, longitude_deg, velocity_inertial_ms, velocity_ground_ms,
    flight_path_angle_deg, heading_deg, alpha_deg, beta_deg, bank_deg, mach,
    dynamic_pressure_pa, heat_flux_wm2, axial_acceleration_g0, mass_kg,
    elevon_left_deg, elevon_right_deg, rudder_deg, canard_deg, equivalence_ratio,
    thrust_elevation_deg, rcs_cx, rcs_cy, rcs_cz,
    semi_major_axis_m, eccentricity, inclination_deg, raan_deg

and, for the closed-loop ascents, the G&C commands of the row's update instant (COMMAND_COLUMNS):

    phase, gamma_ref_deg, heading_ref_deg, alpha_cmd_deg, bank_cmd_deg
"""

import math

import numpy as np

from ..gnc import layout as C

from ..model.flight_state import (FC_AXIAL_ACCELERATION, FC_DYNAMIC_PRESSURE, FC_HEAT_FLUX, FC_MACH, FS_ALTITUDE,
                                  FS_ANGLE_OF_ATTACK, FS_BANK, FS_FLIGHT_PATH_ANGLE, FS_GROUND_SPEED, FS_HEADING,
                                  FS_INERTIAL_SPEED, FS_LATITUDE, FS_LONGITUDE, FS_SIDESLIP)
from ..model.orbit import KEP_ECCENTRICITY, KEP_INCLINATION, KEP_RAAN, KEP_SEMI_MAJOR_AXIS, cartesian_to_kepler_array
from ..model.vehicle import model as M

TRAJECTORY_COLUMNS = (
    "t_s", "altitude_m", "latitude_deg", "longitude_deg", "velocity_inertial_ms", "velocity_ground_ms",
    "flight_path_angle_deg", "heading_deg", "alpha_deg", "beta_deg", "bank_deg", "mach",
    "dynamic_pressure_pa", "heat_flux_wm2", "axial_acceleration_g0", "mass_kg",
    "elevon_left_deg", "elevon_right_deg", "rudder_deg", "canard_deg", "equivalence_ratio",
    "thrust_elevation_deg", "rcs_cx", "rcs_cy", "rcs_cz",
    "semi_major_axis_m", "eccentricity", "inclination_deg", "raan_deg",
)


def trajectory_row(t, state, flight_condition, actuators, mu) -> dict:
    """One trajectory row from the state, the flight-condition vector and the held actuators."""
    d = math.degrees
    fc = flight_condition
    kep = cartesian_to_kepler_array(np.ascontiguousarray(state[M.X_POSITION:M.X_POSITION + 3]),
                                    np.ascontiguousarray(state[M.X_VELOCITY:M.X_VELOCITY + 3]), mu)
    return {
        "t_s": t,
        "altitude_m": fc[FS_ALTITUDE],
        "latitude_deg": d(fc[FS_LATITUDE]),
        "longitude_deg": d(fc[FS_LONGITUDE]),
        "velocity_inertial_ms": fc[FS_INERTIAL_SPEED],
        "velocity_ground_ms": fc[FS_GROUND_SPEED],
        "flight_path_angle_deg": d(fc[FS_FLIGHT_PATH_ANGLE]),
        "heading_deg": d(fc[FS_HEADING]),
        "alpha_deg": d(fc[FS_ANGLE_OF_ATTACK]),
        "beta_deg": d(fc[FS_SIDESLIP]),
        "bank_deg": d(fc[FS_BANK]),
        "mach": fc[FC_MACH],
        "dynamic_pressure_pa": fc[FC_DYNAMIC_PRESSURE],
        "heat_flux_wm2": fc[FC_HEAT_FLUX],
        "axial_acceleration_g0": fc[FC_AXIAL_ACCELERATION],
        "mass_kg": state[M.X_MASS],
        "elevon_left_deg": d(actuators[M.U_ELEVON_LEFT]),
        "elevon_right_deg": d(actuators[M.U_ELEVON_RIGHT]),
        "rudder_deg": d(actuators[M.U_RUDDER]),
        "canard_deg": d(actuators[M.U_CANARD]),
        "equivalence_ratio": actuators[M.U_EQUIVALENCE_RATIO],
        "thrust_elevation_deg": d(actuators[M.U_THRUST_ELEVATION]),
        "rcs_cx": actuators[M.U_RCS_X],
        "rcs_cy": actuators[M.U_RCS_Y],
        "rcs_cz": actuators[M.U_RCS_Z],
        "semi_major_axis_m": kep[KEP_SEMI_MAJOR_AXIS],
        "eccentricity": kep[KEP_ECCENTRICITY],
        "inclination_deg": d(kep[KEP_INCLINATION]),
        "raan_deg": d(kep[KEP_RAAN]),
    }


#: the G&C command columns of an ascent's trajectory (gnc.layout C_* slots), after TRAJECTORY_COLUMNS
COMMAND_COLUMNS = ("phase", "gamma_ref_deg", "heading_ref_deg", "alpha_cmd_deg", "bank_cmd_deg")


def command_columns(commands) -> dict:
    """The COMMAND_COLUMNS of a row from the G&C command vector (gnc.layout C_* layout)."""
    d = math.degrees
    return {"phase": C.PHASE_NAMES[int(commands[C.C_PHASE])], "gamma_ref_deg": d(commands[C.C_GAMMA_REF]),
            "heading_ref_deg": d(commands[C.C_HEADING_REF]), "alpha_cmd_deg": d(commands[C.C_ALPHA_CMD]),
            "bank_cmd_deg": d(commands[C.C_BANK_CMD])}
