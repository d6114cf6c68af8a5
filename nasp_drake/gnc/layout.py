"""Layout of the G&C vectors the kernels read: every slot has its name, unit and meaning here and nowhere else.

``G_*``: slots of the settings vector built by :func:`nasp_drake.gnc.settings.pack` (gains, limits, the
reference-trajectory nodes of a decision vector). ``C_*``: slots of the command/diagnostics vector passed
along the G&C chain (nasp_drake.gnc.chain). ``PHASE_*``: the latched flight phase. ``LAW_*``: values of the
G_CONTROL_LAW slot. The stage kernels read these integers as compile-time globals.
"""

from __future__ import annotations

import math

from ..runtime.layout import VectorLayout

DEG = math.pi / 180.0

PHASE_ASCENT, PHASE_PULL_UP, PHASE_COAST = 0, 1, 2
#: robust law 14 (pull_up_rule "energy"): the ascent can no longer reach the pull-up condition before the time
#: limit; the simulator ends the run there (termination CANNOT_REACH_TARGET), no G&C stage ever flies this phase
PHASE_ABANDONED = 3
PHASE_NAMES = ("ascent", "pull_up", "coast", "abandoned")

N_GAMMA_NODES = 6
N_ALPHA_NODES = 3

#: values of the G_CONTROL_LAW slot (GncSettings.control_law): the thesis-faithful laws of chapter 6, or the
#: robust pitch loop of nasp_drake.gnc.robust (hedged alpha INDI, q-scheduled gains, pull-up alpha
#: limiter, minimum-loss trim allocation). See docs/control_robustness.md.
CONTROL_LAWS = ("thesis", "robust")
LAW_THESIS, LAW_ROBUST = 0.0, 1.0

#: values of the G_PULL_UP_RULE slot (GncSettings.pull_up_rule): the constant minimum pull-up speed of robust law 7,
#: or the computed minimum pull-up speed with the progress check of robust law 14 (gnc.robust)
PULL_UP_RULES = ("speed_gate", "energy")
RULE_SPEED_GATE, RULE_ENERGY = 0.0, 1.0

SETTINGS = VectorLayout("G&C settings", (
    ("k_v", 1, "1/s", "speed gain (eq 6.49)"),
    ("k_gamma", 1, "1/s", "flight-path-angle gain (eq 6.49)"),
    ("k_chi", 1, "1/s", "heading gain (eq 6.49)"),
    ("k_bank_1", 1, "1/s", "bank-rate gain in the ascent (eq 6.50a)"),
    ("k_alpha_1", 1, "1/s", "alpha-rate gain in the ascent (eq 6.50a)"),
    ("k_beta_1", 1, "1/s", "sideslip-rate gain in the ascent (eq 6.50a)"),
    ("k_bank_2", 1, "1/s", "bank-rate gain from the pull-up on (eq 6.50b)"),
    ("k_alpha_2", 1, "1/s", "alpha-rate gain from the pull-up on (eq 6.50b)"),
    ("k_beta_2", 1, "1/s", "sideslip-rate gain from the pull-up on (eq 6.50b)"),
    ("k_p", 1, "1/s", "roll-acceleration gain (eq 6.51)"),
    ("k_q", 1, "1/s", "pitch-acceleration gain (eq 6.51)"),
    ("k_r", 1, "1/s", "yaw-acceleration gain (eq 6.51)"),
    ("nu_v_cap", 1, "m/s^2", "speed virtual-control cap for the axial limit (section 6.2.1)"),
    ("dynamic_pressure_limit", 1, "Pa", "dynamic-pressure limit the guidance holds (Table 8.6)"),
    ("heat_flux_limit", 1, "W/m^2", "heat-flux limit the guidance holds (Table 8.6)"),
    ("max_equivalence_ratio", 1, "-", "largest equivalence ratio (decision vector)"),
    ("alpha_min", 1, "rad", "smallest commanded angle of attack (Table 4.4)"),
    ("alpha_max", 1, "rad", "largest commanded angle of attack (Table 4.4)"),
    ("elevon_limit", 1, "rad", "elevon deflection limit (Table 4.4)"),
    ("rudder_limit", 1, "rad", "rudder deflection limit (Table 4.4)"),
    ("canard_limit", 1, "rad", "canard deflection limit (Table 4.4)"),
    ("tvc_limit", 1, "rad", "thrust-vector elevation limit (section 4.2.2)"),
    ("max_step", 1, "rad", "largest surface move per 0.1 s update (section 6.3.1)"),
    ("nu_gamma_weight", 1, "-", "weight of nu_gamma in the bank law (eq 6.48)"),
    ("pull_up_altitude", 1, "m", "pull-up altitude (decision vector)"),
    ("cutoff_altitude", 1, "m", "engine cut-off altitude (decision vector)"),
    ("heading_guidance", 1, "-", "1: lateral heading guidance (eqs 5.24-5.29), 0: launch heading held"),
    ("target_inclination", 1, "rad", "target inclination (Table 5.10)"),
    ("delta_i0", 1, "rad", "initial inclination deviation (eq 5.26, decision vector)"),
    ("steepness", 1, "-", "b of eq 5.26 (decision vector)"),
    ("x_half", 1, "-", "x_1/2 of eq 5.28 (decision vector)"),
    ("target_speed", 1, "m/s", "circular speed at the target altitude (eq 5.25)"),
    ("canard_mach", 1, "-", "canard trim below this Mach number, thrust vector above (section 6.2.3)"),
    ("control_law", 1, "-", "LAW_THESIS or LAW_ROBUST (GncSettings.control_law)"),
    ("alpha_gain_q_ref", 1, "Pa", "K_alpha scaled by q / q_ref below it (robust law 2)"),
    ("alpha_gain_floor", 1, "-", "smallest scale of K_alpha (robust law 2)"),
    ("alpha_error_max_ascent", 1, "rad", "largest alpha_cmd - alpha in the ascent (robust law 3)"),
    ("alpha_error_max_pull_up", 1, "rad", "largest alpha_cmd - alpha from the pull-up on (robust law 3)"),
    ("tvc_saturation_margin", 1, "rad", "TVC this close to its limit counts as saturated (robust law 4)"),
    ("elevon_trim_share", 1, "-", "mean elevon beyond this share of its limit: authority spent (robust law 4)"),
    ("pull_up_speed_min", 1, "m/s", "inertial speed before the pull-up may begin (robust law 7)"),
    ("elevon_trim_max", 1, "rad", "largest elevon trim deflection of the allocation (robust law 6)"),
    ("bank_limit", 1, "rad", "largest commanded bank angle (robust law 9)"),
    ("bank_error_max", 1, "rad", "largest bank_cmd - bank (robust law 9)"),
    ("vertex_heading_sensitivity", 1, "rad/rad", "d(chi_ref)/d(latitude) beyond which the heading law hands over "
                                                 "(robust law 10)"),
    ("update_period", 1, "s", "G&C update period, the RK4 step (section 7.2.3); robust law 13 cuts the engine "
                              "inside it"),
    ("pull_up_rule", 1, "-", "RULE_SPEED_GATE (robust law 7) or RULE_ENERGY (robust law 14; GncSettings.pull_up_rule)"),
    ("pull_up_altitude_min", 1, "m", "lowest altitude of a pull-up under robust law 14"),
    ("pull_up_check_period", 1, "s", "window of robust law 14's progress check"),
    ("pull_up_horizon", 1, "s", "time by which robust law 14 requires the pull-up condition to be reachable"),
    ("gamma_node_altitudes", N_GAMMA_NODES, "m", "altitudes of the flight-path-angle nodes (Table 5.1)"),
    ("gamma_nodes", N_GAMMA_NODES, "rad", "flight-path angles at the nodes (decision vector)"),
    ("gamma_node_derivatives", N_GAMMA_NODES, "rad/m", "slopes of the flight-path-angle spline at the nodes"),
    ("alpha_node_altitudes", N_ALPHA_NODES, "m", "altitudes of the angle-of-attack nodes (section 5.3.1)"),
    ("alpha_nodes", N_ALPHA_NODES, "rad", "angles of attack at the nodes (decision vector)"),
    ("alpha_node_derivatives", N_ALPHA_NODES, "rad/m", "slopes of the angle-of-attack spline at the nodes"),
))
(G_K_V, G_K_GAMMA, G_K_CHI, G_K_BANK_1, G_K_ALPHA_1, G_K_BETA_1, G_K_BANK_2, G_K_ALPHA_2, G_K_BETA_2, G_K_P, G_K_Q,
 G_K_R, G_NU_V_CAP, G_Q_LIMIT, G_HEAT_LIMIT, G_PHI_MAX, G_ALPHA_MIN, G_ALPHA_MAX, G_ELEVON_LIMIT, G_RUDDER_LIMIT,
 G_CANARD_LIMIT, G_TVC_LIMIT, G_MAX_STEP, G_NU_GAMMA_WEIGHT, G_H_PULL_UP, G_H_CUTOFF, G_HEADING_GUIDANCE,
 G_TARGET_INCLINATION, G_DELTA_I0, G_STEEPNESS, G_X_HALF, G_TARGET_SPEED, G_CANARD_MACH, G_CONTROL_LAW,
 G_Q_SCHEDULE_REF, G_GAIN_FLOOR, G_ALPHA_ERROR_ASCENT, G_ALPHA_ERROR_PULL_UP, G_TVC_MARGIN, G_ELEVON_TRIM_SHARE,
 G_PULL_UP_SPEED_MIN, G_ELEVON_TRIM_MAX, G_BANK_LIMIT, G_BANK_ERROR_MAX, G_VERTEX_GUARD, G_UPDATE_PERIOD,
 G_PULL_UP_RULE, G_PULL_UP_ALTITUDE_MIN, G_PULL_UP_CHECK_PERIOD, G_PULL_UP_HORIZON, G_GAMMA_H, G_GAMMA, G_GAMMA_D, G_ALPHA_H, G_ALPHA, G_ALPHA_D) = SETTINGS.offsets
G_SIZE = SETTINGS.size

COMMANDS = VectorLayout("G&C commands and diagnostics", (
    ("phase", 1, "-", "latched flight phase (PHASE_*)"),
    ("gamma_ref", 1, "rad", "reference flight-path angle (eqs 5.1-5.4)"),
    ("heading_ref", 1, "rad", "reference heading (eqs 5.24-5.29)"),
    ("alpha_cmd", 1, "rad", "commanded angle of attack"),
    ("bank_cmd", 1, "rad", "commanded bank angle (eq 6.48)"),
    ("beta_cmd", 1, "rad", "commanded sideslip angle"),
    ("p_cmd", 1, "rad/s", "commanded roll rate (eq 6.50)"),
    ("q_cmd", 1, "rad/s", "commanded pitch rate (eq 6.50)"),
    ("r_cmd", 1, "rad/s", "commanded yaw rate (eq 6.50)"),
    ("speed_max", 1, "m/s", "largest speed the dynamic-pressure and heat-flux limits allow here (section 6.2.1)"),
    ("nu_v", 1, "m/s^2", "speed virtual control of the throttle law (eq 6.49)"),
    ("gammadot0", 1, "rad/s", "flight-path-angle rate of the forces at the update (eq 6.12), the drift the "
                                        "alpha law inverts around"),
    ("chidot0", 1, "rad/s", "heading rate of the forces at the update (eq 6.12), the drift the bank law "
                                      "inverts around"),
    ("elevon_trim", 1, "rad", "mean elevon trim deflection of the allocation (robust law 6)"),
))
(C_PHASE, C_GAMMA_REF, C_HEADING_REF, C_ALPHA_CMD, C_BANK_CMD, C_BETA_CMD, C_P_CMD, C_Q_CMD, C_R_CMD,
 C_SPEED_MAX, C_NU_V, C_GAMMADOT0, C_CHIDOT0, C_ELEVON_TRIM) = COMMANDS.offsets
C_SIZE = COMMANDS.size
