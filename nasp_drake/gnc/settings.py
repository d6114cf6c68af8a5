"""Settings of the guidance, control and trim laws (thesis chapter 6) and their packing for the kernels.

:class:`GncSettings` holds every gain and limit with its source; :func:`pack` turns it (plus the
reference-trajectory nodes of a decision vector) into the ``G_*`` vector laid out in
:mod:`nasp_drake.gnc.layout`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import mission
from .layout import (CONTROL_LAWS, DEG, G_PULL_UP_ALTITUDE_MIN, G_PULL_UP_CHECK_PERIOD, G_PULL_UP_HORIZON,
                     G_PULL_UP_RULE, PULL_UP_RULES, RULE_ENERGY, RULE_SPEED_GATE, G_BANK_ERROR_MAX, G_BANK_LIMIT, G_VERTEX_GUARD, LAW_ROBUST, LAW_THESIS,
                     N_ALPHA_NODES, N_GAMMA_NODES, G_ALPHA, G_ALPHA_D, G_ALPHA_ERROR_ASCENT, G_ALPHA_ERROR_PULL_UP,
                     G_ALPHA_H, G_ALPHA_MAX, G_ALPHA_MIN, G_CANARD_LIMIT, G_CANARD_MACH, G_CONTROL_LAW, G_DELTA_I0,
                     G_ELEVON_LIMIT, G_ELEVON_TRIM_MAX, G_ELEVON_TRIM_SHARE, G_GAIN_FLOOR, G_GAMMA, G_GAMMA_D,
                     G_GAMMA_H, G_HEADING_GUIDANCE, G_HEAT_LIMIT, G_H_CUTOFF, G_H_PULL_UP, G_K_ALPHA_1, G_K_ALPHA_2,
                     G_K_BANK_1, G_K_BANK_2, G_K_BETA_1, G_K_BETA_2, G_K_CHI, G_K_GAMMA, G_K_P, G_K_Q, G_K_R, G_K_V,
                     G_MAX_STEP, G_NU_GAMMA_WEIGHT, G_NU_V_CAP, G_PHI_MAX, G_PULL_UP_SPEED_MIN, G_Q_LIMIT,
                     G_Q_SCHEDULE_REF, G_RUDDER_LIMIT, G_SIZE, G_STEEPNESS, G_TARGET_INCLINATION, G_TARGET_SPEED,
                     G_TVC_LIMIT, G_TVC_MARGIN, G_UPDATE_PERIOD, G_X_HALF)


@dataclass(frozen=True)
class GncSettings:
    """Gains and limits of the G&C system (thesis chapter 6; SI units and radians)."""

    k_v: float = 4.0  # [1/s] speed gain, eq 6.49
    k_gamma: float = 0.8  # [1/s] flight-path-angle gain, eq 6.49
    k_chi: float = 0.4  # [1/s] heading gain, eq 6.49
    k_rate_phase_1: tuple = (2.0, 2.0, 2.0)  # [1/s] bank, alpha, sideslip rate gains in the ascent, eq 6.50a
    k_rate_phase_2: tuple = (0.5, 0.5, 0.5)  # [1/s] the same from the pull-up on, eq 6.50b
    k_acceleration: tuple = (3.0, 3.0, 3.0)  # [1/s] roll, pitch, yaw acceleration gains, eq 6.51
    nu_v_cap: float = 9.2  # [m/s^2] speed virtual-control cap for the 1 g0 axial limit, section 6.2.1
    dynamic_pressure_limit: float = mission.MISSION.limits.dynamic_pressure_max_pa  # [Pa] Table 8.6
    heat_flux_limit: float = mission.MISSION.limits.heat_flux_max_wm2  # [W/m^2] 8000 kW/m^2, Table 8.6
    alpha_min: float = -1.0 * DEG  # [rad] commanded alpha range = tabulated range, Table 4.4
    alpha_max: float = 12.0 * DEG  # [rad]
    elevon_limit: float = 20.0 * DEG  # [rad] Table 4.4
    rudder_limit: float = 20.0 * DEG  # [rad] Table 4.4
    canard_limit: float = 10.0 * DEG  # [rad] Table 4.4
    tvc_limit: float = 25.0 * DEG  # [rad] section 4.2.2 (Mooij 1998)
    max_step: float = 4.0 * DEG  # [rad per 0.1 s update] 40 deg/s deflection rate limit, section 6.3.1
    nu_gamma_weight: float = 0.01  # [-] weight of nu_gamma in the bank law, eq 6.48
    canard_mach: float = mission.CANARD_CUTOFF_MACH  # [-] canard trim below, TVC above (section 6.2.3)
    target_inclination: float = mission.TARGET_INCLINATION_RAD  # [rad] Table 5.10
    target_speed: float = mission.TARGET_SPEED_MS  # [m/s] circular speed at 120 km (Table 5.10), V_circ of eq 5.25
    gamma_node_altitudes: tuple = (0.0, 10.0e3, 20.0e3, 30.0e3, 40.0e3)  # [m] first five gamma nodes, Table 5.1
    alpha_mid_altitude: float = 60.0e3  # [m] middle alpha node (section 5.3.1)
    control_law: str = "robust"  # [-] "robust" (default, gnc.robust) or "thesis" (chapter 6 as printed)
    # robust law only (gnc.robust; ignored with control_law = "thesis")
    alpha_gain_q_ref: float = 40.0e3  # [Pa] K_alpha scaled by q / q_ref below it (robust law 2)
    alpha_gain_floor: float = 0.25  # [-] smallest scale of K_alpha (robust law 2)
    alpha_error_max_ascent: float = 2.0 * DEG  # [rad] largest alpha_cmd - alpha in the ascent (robust law 3)
    alpha_error_max_pull_up: float = 1.0 * DEG  # [rad] the same from the pull-up on (robust law 3)
    tvc_saturation_margin: float = 0.5 * DEG  # [rad] TVC this close to its limit counts as saturated (law 4)
    elevon_trim_share: float = 0.6  # [-] and mean elevon beyond this share of its limit: authority spent (law 4)
    elevon_trim_max: float = 5.0 * DEG  # [rad] largest elevon trim deflection of the allocation (law 6); 0: off
    pull_up_speed_min: float = 7650.0  # [m/s] inertial speed before the pull-up may begin (law 7, thesis ch. 9)
    bank_limit: float = 45.0 * DEG  # [rad] largest commanded bank angle (robust law 9)
    bank_error_max: float = 1.0 * DEG  # [rad] largest bank_cmd - bank (robust law 9)
    vertex_heading_sensitivity: float = 5.5  # [rad/rad] d(chi_ref)/d(latitude) beyond which the heading law hands over (law 10)
    update_period: float = 0.1  # [s] G&C update period = RK4 step (section 7.2.3); the cut-off of law 13 lies inside it
    # when the pull-up begins (robust law only): "speed_gate" (default) = at the pull-up altitude once the inertial
    # speed reaches the constant pull_up_speed_min (law 7); "energy" = robust law 14 (gnc.robust): at or above
    # pull_up_altitude_min once the inertial speed reaches the minimum pull-up speed computed from the state (the
    # Kepler coast from the pull-up to 120 km with the climb the pull-up lift adds, thesis section 10.2), and the
    # ascent ends (termination "cannot_reach_target") once, at its speed gain over the last
    # pull_up_check_period, it would meet that speed only after pull_up_horizon; the decision's pull-up altitude
    # then only places the first alpha node
    pull_up_rule: str = "speed_gate"
    pull_up_altitude_min: float = 40.0e3  # [m] no pull-up below (law 14): the last climb node of Table 5.1
    pull_up_check_period: float = 100.0  # [s] window of the speed-gain estimate of law 14's progress check
    pull_up_horizon: float = mission.MISSION.limits.duration_max_s  # [s] Table 5.11 time limit (law 14)

    def __post_init__(self):
        if self.control_law not in CONTROL_LAWS:
            raise ValueError(f"control_law must be one of {', '.join(CONTROL_LAWS)}; got {self.control_law!r}")
        if self.pull_up_rule not in PULL_UP_RULES:
            raise ValueError(f"pull_up_rule must be one of {', '.join(PULL_UP_RULES)}; got {self.pull_up_rule!r}")
        if self.pull_up_rule != "speed_gate" and self.control_law != "robust":
            raise ValueError("pull_up_rule 'energy' is a robust law: it needs control_law = 'robust'")


def pack(settings: GncSettings, gamma_nodes, alpha_nodes, pull_up_altitude, cutoff_altitude, phi_max,
         heading_guidance=False, delta_i0=0.0, steepness=3.0, x_half=0.5, gamma_derivatives=None,
         alpha_derivatives=None) -> np.ndarray:
    """The G_* vector for one decision vector (angles in rad, altitudes in m)."""
    g = np.zeros(G_SIZE)
    s = settings
    g[G_K_V], g[G_K_GAMMA], g[G_K_CHI] = s.k_v, s.k_gamma, s.k_chi
    g[G_K_BANK_1], g[G_K_ALPHA_1], g[G_K_BETA_1] = s.k_rate_phase_1
    g[G_K_BANK_2], g[G_K_ALPHA_2], g[G_K_BETA_2] = s.k_rate_phase_2
    g[G_K_P], g[G_K_Q], g[G_K_R] = s.k_acceleration
    g[G_NU_V_CAP] = s.nu_v_cap
    g[G_Q_LIMIT] = s.dynamic_pressure_limit
    g[G_HEAT_LIMIT] = s.heat_flux_limit
    g[G_PHI_MAX] = phi_max
    g[G_ALPHA_MIN], g[G_ALPHA_MAX] = s.alpha_min, s.alpha_max
    g[G_ELEVON_LIMIT], g[G_RUDDER_LIMIT], g[G_CANARD_LIMIT], g[G_TVC_LIMIT] = (
        s.elevon_limit, s.rudder_limit, s.canard_limit, s.tvc_limit)
    g[G_MAX_STEP] = s.max_step
    g[G_NU_GAMMA_WEIGHT] = s.nu_gamma_weight
    g[G_H_PULL_UP] = pull_up_altitude
    g[G_H_CUTOFF] = cutoff_altitude
    g[G_HEADING_GUIDANCE] = 1.0 if heading_guidance else 0.0
    g[G_TARGET_INCLINATION] = s.target_inclination
    g[G_DELTA_I0], g[G_STEEPNESS], g[G_X_HALF] = delta_i0, steepness, x_half
    g[G_TARGET_SPEED] = s.target_speed
    g[G_CANARD_MACH] = s.canard_mach
    g[G_CONTROL_LAW] = LAW_ROBUST if s.control_law == "robust" else LAW_THESIS
    g[G_Q_SCHEDULE_REF], g[G_GAIN_FLOOR] = s.alpha_gain_q_ref, s.alpha_gain_floor
    g[G_ALPHA_ERROR_ASCENT], g[G_ALPHA_ERROR_PULL_UP] = s.alpha_error_max_ascent, s.alpha_error_max_pull_up
    g[G_TVC_MARGIN] = s.tvc_saturation_margin
    g[G_ELEVON_TRIM_SHARE] = s.elevon_trim_share
    g[G_PULL_UP_SPEED_MIN] = s.pull_up_speed_min
    g[G_ELEVON_TRIM_MAX] = s.elevon_trim_max
    g[G_BANK_LIMIT], g[G_BANK_ERROR_MAX] = s.bank_limit, s.bank_error_max
    g[G_VERTEX_GUARD] = s.vertex_heading_sensitivity
    g[G_UPDATE_PERIOD] = s.update_period
    g[G_PULL_UP_RULE] = RULE_ENERGY if s.pull_up_rule == "energy" else RULE_SPEED_GATE
    g[G_PULL_UP_ALTITUDE_MIN] = s.pull_up_altitude_min
    g[G_PULL_UP_CHECK_PERIOD] = s.pull_up_check_period
    g[G_PULL_UP_HORIZON] = s.pull_up_horizon
    gamma_nodes = np.asarray(gamma_nodes, dtype=float)
    alpha_nodes = np.asarray(alpha_nodes, dtype=float)
    if gamma_nodes.shape != (N_GAMMA_NODES,) or alpha_nodes.shape != (N_ALPHA_NODES,):
        raise ValueError(f"expected {N_GAMMA_NODES} flight-path-angle and {N_ALPHA_NODES} angle-of-attack nodes")
    g[G_GAMMA_H:G_GAMMA_H + N_GAMMA_NODES] = list(s.gamma_node_altitudes) + [pull_up_altitude]
    g[G_GAMMA:G_GAMMA + N_GAMMA_NODES] = gamma_nodes
    g[G_ALPHA_H:G_ALPHA_H + N_ALPHA_NODES] = [pull_up_altitude, s.alpha_mid_altitude, cutoff_altitude]
    g[G_ALPHA:G_ALPHA + N_ALPHA_NODES] = alpha_nodes
    from .reference import alpha_node_derivatives_kernel, gamma_node_derivatives_kernel

    gamma_d = np.empty(N_GAMMA_NODES)
    alpha_d = np.empty(N_ALPHA_NODES)
    gamma_node_derivatives_kernel(g[G_GAMMA_H:G_GAMMA_H + N_GAMMA_NODES].copy(), gamma_nodes, gamma_d)
    alpha_node_derivatives_kernel(g[G_ALPHA_H:G_ALPHA_H + N_ALPHA_NODES].copy(), alpha_nodes, alpha_d)
    g[G_GAMMA_D:G_GAMMA_D + N_GAMMA_NODES] = gamma_d if gamma_derivatives is None else gamma_derivatives
    g[G_ALPHA_D:G_ALPHA_D + N_ALPHA_NODES] = alpha_d if alpha_derivatives is None else alpha_derivatives
    return g
