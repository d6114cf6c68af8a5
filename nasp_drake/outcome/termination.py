"""Termination conditions of a run (thesis Table 5.11), one kernel for both simulation paths."""

import math

import numpy as np

from ..runtime.jit import kernel

from ..model.mission import MISSION
from ..model.vehicle import model as M

RUNNING = 0
ALTITUDE_BELOW_MINIMUM = 1
TARGET_ALTITUDE_REACHED = 2
MASS_BELOW_EMPTY = 3
TIME_LIMIT = 4
ALPHA_BELOW_MINIMUM = 5
ALPHA_ABOVE_MAXIMUM = 6
NON_FINITE_STATE = 7
APOGEE_BELOW_TARGET = 8
#: robust law 14 (GncSettings.pull_up_rule = "energy"): the guidance found that the ascent, at its current speed
#: gain, would reach its computed minimum pull-up speed only after the time limit; set by the simulator from the
#: G&C phase (layout.PHASE_ABANDONED), never by termination_code (which sees the state only)
CANNOT_REACH_TARGET = 9

REASONS = {
    RUNNING: "running",
    ALTITUDE_BELOW_MINIMUM: "altitude_below_minimum",
    TARGET_ALTITUDE_REACHED: "target_altitude_reached",
    MASS_BELOW_EMPTY: "mass_below_empty",
    TIME_LIMIT: "time_limit",
    ALPHA_BELOW_MINIMUM: "alpha_below_minimum",
    ALPHA_ABOVE_MAXIMUM: "alpha_above_maximum",
    NON_FINITE_STATE: "non_finite_state",
    APOGEE_BELOW_TARGET: "apogee_below_target",
    CANNOT_REACH_TARGET: "cannot_reach_target",
}

#: Falling back (inertial radial velocity r . v < 0) above this altitude ends an ascent: the vehicle has
#: passed an apogee below the target altitude (an energy shortfall at the pull-up). Not in Table 5.11:
#: there such a run coasts back into the atmosphere at several hundred kPa, where it ends on an alpha or
#: altitude limit that hides the cause and costs up to 1000 s of simulation. 60 km is the lowest
#: cut-off altitude of the thesis's search spaces (Tables 8.7-8.13), so above it the vehicle is in its
#: pull-up or coast and only climbs while it is on its way to orbit.
FALL_BACK_ALTITUDE_M = 60.0e3

# limits vector layout
(T_ALTITUDE_MIN, T_ALTITUDE_MAX, T_MASS_MIN, T_TIME_MAX, T_ALPHA_MIN, T_ALPHA_MAX, T_FALL_BACK_ALTITUDE,
 T_SIZE) = range(8)


_TABLE_5_11 = MISSION.limits


def termination_limits(altitude_min_m=_TABLE_5_11.altitude_min_m, altitude_max_m=_TABLE_5_11.altitude_max_m,
                       mass_min_kg=MISSION.masses.empty_mass_kg, duration_max_s=_TABLE_5_11.duration_max_s,
                       alpha_min_rad=_TABLE_5_11.alpha_min_rad, alpha_max_rad=_TABLE_5_11.alpha_max_rad,
                       fall_back_altitude_m=np.inf) -> np.ndarray:
    """Limits of thesis Table 5.11 (defaults: nasp_drake.model.mission); pass +-inf to disable one. The empty
    mass is the mission's default mass preset (nasp_drake.model.mission.MASS_PRESETS). ``fall_back_altitude_m``:
    falling back above it ends the run (APOGEE_BELOW_TARGET; off by default, ascents use
    FALL_BACK_ALTITUDE_M)."""
    limits = np.empty(T_SIZE)
    limits[T_ALTITUDE_MIN] = altitude_min_m
    limits[T_ALTITUDE_MAX] = altitude_max_m
    limits[T_MASS_MIN] = mass_min_kg
    limits[T_TIME_MAX] = duration_max_s
    limits[T_ALPHA_MIN] = alpha_min_rad
    limits[T_ALPHA_MAX] = alpha_max_rad
    limits[T_FALL_BACK_ALTITUDE] = fall_back_altitude_m
    return limits


@kernel
def termination_code(time, state, altitude, alpha, limits):
    """First condition of Table 5.11 met after a step (RUNNING if none); time counts from launch."""
    for k in range(state.shape[0]):
        if not math.isfinite(state[k]):
            return NON_FINITE_STATE
    if altitude < limits[T_ALTITUDE_MIN]:
        return ALTITUDE_BELOW_MINIMUM
    if altitude > limits[T_ALTITUDE_MAX]:
        return TARGET_ALTITUDE_REACHED
    if state[M.X_MASS] < limits[T_MASS_MIN]:
        return MASS_BELOW_EMPTY
    if altitude > limits[T_FALL_BACK_ALTITUDE]:
        radial_velocity = (state[M.X_POSITION] * state[M.X_VELOCITY] + state[M.X_POSITION + 1] * state[M.X_VELOCITY + 1]
                           + state[M.X_POSITION + 2] * state[M.X_VELOCITY + 2])
        if radial_velocity < 0.0:
            return APOGEE_BELOW_TARGET
    if alpha < limits[T_ALPHA_MIN]:
        return ALPHA_BELOW_MINIMUM
    if alpha > limits[T_ALPHA_MAX]:
        return ALPHA_ABOVE_MAXIMUM
    if time >= limits[T_TIME_MAX] - 1e-9:
        return TIME_LIMIT
    return RUNNING
