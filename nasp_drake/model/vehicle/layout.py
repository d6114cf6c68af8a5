"""The plant's vectors, each laid out once: name, size, unit and meaning of every slot (named-vector style).

The kernels index the vectors through the integer offsets below (module constants, so numba folds them);
everything else reads names, units and meanings from the :class:`VectorLayout` objects (port docstrings,
trajectory columns, documentation). Offsets and sizes follow from the slot lists: a vector is changed here
and nowhere else.

===========  ==================================================  ==========================================
layout       vector                                              written by
===========  ==================================================  ==========================================
``STATE``    x, 14 continuous states of the plant (eqs 3.28, 3.32)  the integrators
``ACTUATOR`` u, the 9 held commands the plant reads                 the G&C chain (through the hold)
``ENVIRONMENT``  e, US76 and J2 at the vehicle                      ``model.environment_kernel``
``PARAMETER``  p, geometry and Earth constants of a run            ``VehicleData.params``
``COEFFICIENT``  the six aerodynamic coefficients of eq 4.21        ``aerodynamics``
``LOADS``    forces, moments and flight loads of one evaluation    ``model.vehicle_loads``
===========  ==================================================  ==========================================
"""

from __future__ import annotations

from ...runtime.layout import VectorLayout


STATE = VectorLayout("state", (
    ("position_I", 3, "m", "inertial position r_I"),
    ("velocity_I", 3, "m/s", "inertial velocity v_I"),
    ("quaternion_I_B", 4, "-", "attitude quaternion [w, x, y, z] of C_I_B (Drake's order; frames docstring)"),
    ("body_rate_B", 3, "rad/s", "rate of B w.r.t. I in body axes [p, q, r]"),
    ("mass", 1, "kg", "vehicle mass"),
))
X_POSITION, X_VELOCITY, X_QUAT, X_RATE, X_MASS = STATE.offsets
X_SIZE = STATE.size

ACTUATOR = VectorLayout("actuators", (
    ("elevon_left", 1, "rad", "left elevon deflection"),
    ("elevon_right", 1, "rad", "right elevon deflection"),
    ("rudder", 1, "rad", "rudder deflection"),
    ("canard", 1, "rad", "canard deflection (retracted above Mach 0.9)"),
    ("equivalence_ratio", 1, "-", "engine equivalence ratio (throttle, TM Figs 34-35)"),
    ("thrust_elevation", 1, "rad", "thrust-vector elevation angle (eq 3.17)"),
    ("rcs_x", 1, "-", "RCS rolling-moment coefficient (eq 6.47)"),
    ("rcs_y", 1, "-", "RCS pitching-moment coefficient (eq 6.47)"),
    ("rcs_z", 1, "-", "RCS yawing-moment coefficient (eq 6.47)"),
))
(U_ELEVON_LEFT, U_ELEVON_RIGHT, U_RUDDER, U_CANARD, U_EQUIVALENCE_RATIO, U_THRUST_ELEVATION,
 U_RCS_X, U_RCS_Y, U_RCS_Z) = ACTUATOR.offsets
U_SIZE = ACTUATOR.size

ENVIRONMENT = VectorLayout("environment", (
    ("altitude", 1, "m", "altitude above the mean sphere"),
    ("temperature", 1, "K", "US76 temperature"),
    ("pressure", 1, "Pa", "US76 pressure"),
    ("density", 1, "kg/m^3", "US76 density"),
    ("speed_of_sound", 1, "m/s", "US76 speed of sound"),
    ("gravity_I", 3, "m/s^2", "J2 gravitational acceleration in I"),
))
E_ALTITUDE, E_TEMPERATURE, E_PRESSURE, E_DENSITY, E_SPEED_OF_SOUND, E_GRAVITY = ENVIRONMENT.offsets
E_SIZE = ENVIRONMENT.size

PARAMETER = VectorLayout("parameters", (
    ("reference_area", 1, "m^2", "aerodynamic reference area S (TM Table I)"),
    ("span", 1, "m", "reference span b (TM Table I)"),
    ("chord", 1, "m", "mean aerodynamic chord c (TM Table I)"),
    ("centre_of_thrust_aft_of_mrc", 1, "m", "centre of thrust aft of the moment reference centre (thesis 4.2.2)"),
    ("nose_radius", 1, "m", "nose radius of the heat-flux relation (eq 4.25)"),
    ("mu", 1, "m^3/s^2", "Earth's gravitational parameter"),
    ("j2", 1, "-", "Earth's J2"),
    ("r_j2", 1, "m", "reference radius of J2"),
    ("omega_earth", 1, "rad/s", "Earth's rotation rate"),
    ("r_earth", 1, "m", "mean radius of the spherical Earth"),
    ("earth_angle_at_t0", 1, "rad", "Earth rotation angle at t = 0 (from the launch time)"),
    ("density_scale", 1, "-", "multiplies the US76 density and pressure (1 = US76; atmosphere dispersions)"),
))
(P_S_REF, P_B_REF, P_C_REF, P_COT_AFT_OF_MRC, P_NOSE_RADIUS, P_MU, P_J2, P_R_J2, P_OMEGA_EARTH,
 P_R_EARTH, P_EARTH_ANGLE_AT_T0, P_DENSITY_SCALE) = PARAMETER.offsets
P_SIZE = PARAMETER.size

COEFFICIENT = VectorLayout("aerodynamic coefficients", (
    ("CD", 1, "-", "drag coefficient (eq 4.21)"),
    ("CY", 1, "-", "side-force coefficient, positive along +y (TM sign)"),
    ("CL", 1, "-", "lift coefficient"),
    ("Cl", 1, "-", "rolling-moment coefficient about the mrc"),
    ("Cm", 1, "-", "pitching-moment coefficient about the mrc"),
    ("Cn", 1, "-", "yawing-moment coefficient about the mrc"),
))
COEFF_DRAG, COEFF_SIDE_FORCE, COEFF_LIFT, COEFF_ROLL, COEFF_PITCH, COEFF_YAW = COEFFICIENT.offsets
COEFF_SIZE = COEFFICIENT.size

LOADS = VectorLayout("loads", (
    ("alpha_rad", 1, "rad", "angle of attack"),
    ("beta_rad", 1, "rad", "sideslip angle"),
    ("airspeed_ms", 1, "m/s", "airspeed (the air is at rest in the rotating frame)"),
    ("mach", 1, "-", "Mach number"),
    ("dynamic_pressure_pa", 1, "Pa", "dynamic pressure (Table 8.6)"),
    ("heat_flux_wm2", 1, "W/m^2", "stagnation heat flux, Chapman (eq 4.25, Table 8.6)"),
    ("axial_acceleration_g0", 1, "g0", "axial load factor (Table 8.6)"),
    ("thrust_n", 1, "N", "engine thrust (eq 4.22)"),
    ("mass_flow_kgs", 1, "kg/s", "fuel mass flow (eq 4.23)"),
    ("x_cg_m", 1, "m", "c.g. aft of the moment reference centre (TM Fig 33)"),
    ("Ixx_kgm2", 1, "kg m^2", "roll inertia (TM Fig 33)"),
    ("Iyy_kgm2", 1, "kg m^2", "pitch inertia"),
    ("Izz_kgm2", 1, "kg m^2", "yaw inertia"),
    ("aero_force", 3, "N", "aerodynamic force in body axes (eq 4.16)"),
    ("aero_moment", 3, "N m", "aerodynamic moment about the c.g. in body axes (eqs 4.18-4.20)"),
    ("thrust_force", 3, "N", "thrust force in body axes (eq 3.17)"),
    ("thrust_moment", 3, "N m", "thrust moment about the c.g. (eq 4.24)"),
    ("rcs_moment", 3, "N m", "reaction-control moment (eq 6.47)"),
    ("coefficients", COEFF_SIZE, "-", "the aerodynamic coefficients CD, CY, CL, Cl, Cm, Cn (COEFFICIENT layout)"),
))
(L_ALPHA, L_BETA, L_AIRSPEED, L_MACH, L_DYNAMIC_PRESSURE, L_HEAT_FLUX, L_AXIAL_LOAD, L_THRUST, L_MASS_FLOW,
 L_X_CG, L_IXX, L_IYY, L_IZZ, L_F_AERO, L_M_AERO, L_F_THRUST, L_M_THRUST, L_M_RCS, L_COEFF) = LOADS.offsets
L_SIZE = LOADS.size
#: one name per float of the loads vector (logs, the plant's loads port)
LOAD_NAMES = (
    "alpha_rad", "beta_rad", "airspeed_ms", "mach", "dynamic_pressure_pa", "heat_flux_wm2", "axial_acceleration_g0",
    "thrust_n", "mass_flow_kgs", "x_cg_m", "Ixx_kgm2", "Iyy_kgm2", "Izz_kgm2",
    "aero_force_x_n", "aero_force_y_n", "aero_force_z_n", "aero_moment_x_nm", "aero_moment_y_nm", "aero_moment_z_nm",
    "thrust_force_x_n", "thrust_force_y_n", "thrust_force_z_n", "thrust_moment_x_nm", "thrust_moment_y_nm",
    "thrust_moment_z_nm", "rcs_moment_x_nm", "rcs_moment_y_nm", "rcs_moment_z_nm",
    "CD", "CY", "CL", "Cl", "Cm", "Cn",
)
assert len(LOAD_NAMES) == L_SIZE
