"""The G&C chain of one update instant, as five stage kernels (thesis Fig 7.5).

Order within an instant: throttle (guidance, INDI) -> trim (canard or TVC, INDI) -> angle of
attack and bank (guidance, INDI / NDI) -> body-rate commands (NDI) -> surface or RCS commands
(INDI). Each stage reads the actuator vector as left by the previous one (``u_in``; the first
stage gets the held commands of the last update, the INDI ``u0``), re-evaluates the vehicle
model with it where the thesis does, and writes ``u_out`` and the command/diagnostics vector
``cmd_out`` (config.C_*). The Drake systems in nasp_drake.systems.gnc call one stage each; the
fast path calls all five in this order. The phase (config.PHASE_*) is latched: it only advances.
"""

import math

import numpy as np
from numba import njit

from ..flight_state import (FS_ANGLE_OF_ATTACK, FS_BANK, FS_FLIGHT_PATH_ANGLE, FS_GROUND_SPEED, FS_HEADING,
                            FS_LATITUDE, FS_RADIUS, FS_SIDESLIP, FS_SIZE, FS_VELOCITY_EAST,
                            FS_VELOCITY_NORTH, FS_ALTITUDE, flight_state_kernel)
from ..frames import C_A_B, matrix_from_quaternion
from ..vehicle import aerodynamics as A
from ..vehicle import model as M
from ..vehicle.tables import bank_lookup, table_ids
from . import config as C
from .attitude import (body_rate_command, indi_increment, limit_command, pull_up_max_step, rcs_effectiveness,
                       surface_effectiveness)
from .guidance import (alpha_indi, bank_ndi, max_speed, throttle_indi, trajectory_rates, velocity_virtual_control,
                       wrap_angle)
from . import reference as R
from . import robust as RB
from .trim import allocated_elevon_trim_moment, tvc_pitch_effectiveness, trim_increment

# derivative tables the chain reads (ids vector ``gtid``), see gnc_table_ids
(D_CT_PHI, D_CL_BASIC_A, D_CL_EL_A, D_CL_ER_A, D_CL_CA_A,
 D_ROLL_EL, D_ROLL_ER, D_ROLL_RU, D_CM_EL, D_CM_ER, D_CN_RU, D_CY_RU, D_CD_EL, D_CD_ER, D_CL_EL, D_CL_ER,
 D_CM_CA, D_CD_CA, D_CL_CA) = range(19)
GNC_TABLES = (
    "dCT/dequivalence_ratio", "dCL_basic/dalpha", "dCL_elevon_left/dalpha", "dCL_elevon_right/dalpha",
    "dCL_canard/dalpha",
    "dCl_elevon_left/ddelta", "dCl_elevon_right/ddelta", "dCl_rudder/ddelta", "dCm_elevon_left/ddelta",
    "dCm_elevon_right/ddelta", "dCn_rudder/ddelta", "dCY_rudder/ddelta", "dCD_elevon_left/ddelta",
    "dCD_elevon_right/ddelta", "dCL_elevon_left/ddelta", "dCL_elevon_right/ddelta",
    "dCm_canard/ddelta", "dCD_canard/ddelta", "dCL_canard/ddelta",
)


def gnc_table_ids(bank) -> np.ndarray:
    return table_ids(bank, GNC_TABLES, "the derivative tables")


#: Near the highest latitude of the target orbit (inertial heading within 10 deg of east) the heading law
#: of eqs 5.24-5.29 becomes ill-conditioned: its reference heading changes ever faster with latitude and
#: the bank law (eq 6.48) answers with ever larger banks (seen: 56 deg, then loss of control). There the
#: heading no longer steers the inclination, so the heading guidance hands over to wings level, and the
#: vehicle follows its own great circle through the vertex.
NEAR_VERTEX_SIN_HEADING = math.cos(math.radians(10.0))


@njit(cache=True)
def gamma_reference(altitude, gnc):
    """Reference flight-path angle of the packed decision vector (gnc.reference, eq 7.8)."""
    n = C.N_GAMMA_NODES
    return R.gamma_reference(altitude, gnc[C.G_GAMMA_H:C.G_GAMMA_H + n], gnc[C.G_GAMMA:C.G_GAMMA + n],
                             gnc[C.G_GAMMA_D:C.G_GAMMA_D + n])


@njit(cache=True)
def alpha_reference(altitude, gnc):
    """Reference angle of attack from the pull-up to the cut-off (gnc.reference, eq 7.8)."""
    n = C.N_ALPHA_NODES
    return R.alpha_reference(altitude, gnc[C.G_ALPHA_H:C.G_ALPHA_H + n], gnc[C.G_ALPHA:C.G_ALPHA + n],
                             gnc[C.G_ALPHA_D:C.G_ALPHA_D + n])


@njit(cache=True)
def heading_reference(altitude, latitude, gnc, equatorial_surface_speed):
    """Reference ground heading for the target inclination plus the deviation of eqs 5.26-5.29."""
    return R.commanded_heading(altitude, latitude, gnc[C.G_TARGET_INCLINATION], gnc[C.G_H_PULL_UP],
                               gnc[C.G_DELTA_I0], gnc[C.G_STEEPNESS], gnc[C.G_X_HALF], gnc[C.G_TARGET_SPEED],
                               equatorial_surface_speed)


@njit(cache=True)
def phase_for(previous_phase, altitude, gnc, inertial_speed):
    """Latched phase: ascent below the pull-up altitude, pull-up to cut-off, then coast (thesis Fig 6.9).

    With the robust law the pull-up also waits for the inertial speed of robust.pull_up_allowed
    (the minimum pull-up speed that thesis chapter 9 recommends).
    """
    phase = C.PHASE_ASCENT
    if altitude >= gnc[C.G_H_CUTOFF]:
        phase = C.PHASE_COAST
    elif altitude >= gnc[C.G_H_PULL_UP]:
        phase = C.PHASE_PULL_UP
        if gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST and not RB.pull_up_allowed(inertial_speed,
                                                                           gnc[C.G_PULL_UP_SPEED_MIN]):
            phase = C.PHASE_ASCENT  # issue 12, robust law 7: minimum pull-up speed
    return max(phase, previous_phase)


@njit(cache=True)
def _evaluate(t, x, u, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, fs):
    M.environment_kernel(x, params, env)
    M.vehicle_loads(x, u, env, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, loads)
    angle = params[M.P_EARTH_ANGLE_AT_T0] + params[M.P_OMEGA_EARTH] * t
    flight_state_kernel(x[0:3], x[3:6], x[6:10], angle, params[M.P_OMEGA_EARTH], fs)


@njit(cache=True)
def trajectory_forces(x, env, loads, fs):
    """(F_V, F_gamma up, F_chi right) of all forces in TG, and the lift-like and side-like
    non-gravitational forces of the aerodynamic frame at zero bank (for the bank law)."""
    c_i_b = matrix_from_quaternion(x[6:10])
    fb = loads[M.L_F_AERO:M.L_F_AERO + 3] + loads[M.L_F_THRUST:M.L_F_THRUST + 3]
    mass = x[M.X_MASS]
    f_i = np.empty(3)
    for k in range(3):
        f_i[k] = c_i_b[k, 0] * fb[0] + c_i_b[k, 1] * fb[1] + c_i_b[k, 2] * fb[2] + mass * env[M.E_GRAVITY + k]
    r = x[0:3]
    rn = r / math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    gamma, chi = fs[FS_FLIGHT_PATH_ANGLE], fs[FS_HEADING]
    # trajectory axes in I, from the local north-east-down axes rebuilt from r (spherical Earth)
    down = -rn
    z_axis = np.array([0.0, 0.0, 1.0])
    east = np.cross(z_axis, rn)
    ne = math.sqrt(east[0] ** 2 + east[1] ** 2 + east[2] ** 2)
    east = east / ne if ne > 1e-12 else np.array([0.0, 1.0, 0.0])
    north = np.cross(rn, east)
    cg, sg, cc, sc = math.cos(gamma), math.sin(gamma), math.cos(chi), math.sin(chi)
    x_t = cg * (cc * north + sc * east) - sg * down
    y_t = -sc * north + cc * east
    z_t = sg * (cc * north + sc * east) + cg * down
    f_v = f_i[0] * x_t[0] + f_i[1] * x_t[1] + f_i[2] * x_t[2]
    f_chi = f_i[0] * y_t[0] + f_i[1] * y_t[1] + f_i[2] * y_t[2]
    f_gamma = -(f_i[0] * z_t[0] + f_i[1] * z_t[1] + f_i[2] * z_t[2])
    c_a_b = C_A_B(loads[M.L_ALPHA], loads[M.L_BETA])
    fa1 = c_a_b[1, 0] * fb[0] + c_a_b[1, 1] * fb[1] + c_a_b[1, 2] * fb[2]
    fa2 = c_a_b[2, 0] * fb[0] + c_a_b[2, 1] * fb[1] + c_a_b[2, 2] * fb[2]
    gravity = -(env[M.E_GRAVITY] * rn[0] + env[M.E_GRAVITY + 1] * rn[1] + env[M.E_GRAVITY + 2] * rn[2])
    return f_v, f_gamma, f_chi, -fa2, fa1, gravity


@njit(cache=True)
def _lk(meta, axes, limits, values, tid, x0, x1, x2):
    return bank_lookup(meta, axes, limits, values, tid, x0, x1, x2)


@njit(cache=True)
def stage_throttle_core(t, x, u_in, cmd_in, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                        prop_tid, mass_table, gtid, u_out, cmd_out):
    """The law of :func:`stage_throttle` on an evaluation (env, loads, fs) of the model at (x, u_in)."""
    u_out[:] = u_in
    cmd_out[:] = cmd_in
    cmd_out[C.C_PHASE] = phase
    if phase == C.PHASE_COAST:
        u_out[M.U_EQUIVALENCE_RATIO] = 0.0
        return
    speed = fs[FS_GROUND_SPEED]
    v_max = max_speed(env[M.E_DENSITY], gnc[C.G_Q_LIMIT], gnc[C.G_HEAT_LIMIT], params[M.P_NOSE_RADIUS])
    f_v, f_gamma, f_chi, _, _, gravity = trajectory_forces(x, env, loads, fs)
    # The thesis caps dV/dt at 9.2 m/s^2 for the 1 g0 axial limit, which holds in level flight only:
    # climbing at gamma, dV/dt = (T - D)/m - g sin(gamma), so the axial load is kept below the same
    # 9.2 m/s^2 by capping dV/dt at 9.2 - g sin(gamma).
    nu_v = velocity_virtual_control(speed, v_max, gnc[C.G_K_V],
                                    gnc[C.G_NU_V_CAP] - gravity * math.sin(fs[FS_FLIGHT_PATH_ANGLE]))
    vdot0, _, _ = trajectory_rates(f_v, f_gamma, f_chi, x[M.X_MASS], speed, fs[FS_FLIGHT_PATH_ANGLE],
                                   fs[FS_HEADING], fs[FS_RADIUS], fs[FS_LATITUDE], params[M.P_OMEGA_EARTH])
    phi0 = u_in[M.U_EQUIVALENCE_RATIO]
    dct = _lk(meta, axes, limits, values, gtid[D_CT_PHI], loads[M.L_MACH], loads[M.L_DYNAMIC_PRESSURE], phi0)
    phi = throttle_indi(phi0, nu_v, vdot0, dct, loads[M.L_DYNAMIC_PRESSURE], x[M.X_MASS],
                        u_in[M.U_THRUST_ELEVATION], loads[M.L_ALPHA], gnc[C.G_PHI_MAX])
    # the axial load itself (body x, thrust along the vectored line): at a high angle of attack much
    # of the thrust goes into lift, so the speed cap alone lets the axial load exceed its limit
    # (thesis Table 8.6: 1 g0). The incremental engine model bounds the equivalence ratio.
    gain_x = loads[M.L_DYNAMIC_PRESSURE] * dct * math.cos(u_in[M.U_THRUST_ELEVATION])
    if gain_x > 1e-9:
        axial_room = gnc[C.G_NU_V_CAP] * x[M.X_MASS] - loads[M.L_F_AERO] - loads[M.L_F_THRUST]
        phi = min(phi, max(phi0 + axial_room / gain_x, 0.0))
    u_out[M.U_EQUIVALENCE_RATIO] = phi
    cmd_out[C.C_SPEED_MAX] = v_max
    cmd_out[C.C_NU_V] = nu_v


@njit(cache=True)
def stage_throttle(t, x, u_in, cmd_in, phase, params, gnc, meta, axes, limits, values, aero_tid, prop_tid,
                   mass_table, gtid, u_out, cmd_out):
    """Equivalence ratio (eqs 6.9-6.10/6.11, 6.19a-6.22a); engine off in the coast."""
    env, loads, fs = np.empty(M.E_SIZE), np.empty(M.L_SIZE), np.empty(FS_SIZE)
    _evaluate(t, x, u_in, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, fs)
    stage_throttle_core(t, x, u_in, cmd_in, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                        prop_tid, mass_table, gtid, u_out, cmd_out)


@njit(cache=True)
def stage_trim_core(t, x, u_in, cmd_in, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                    prop_tid, mass_table, gtid, u_out, cmd_out):
    """The law of :func:`stage_trim` on an evaluation (env, loads, fs) of the model at (x, u_in)."""
    u_out[:] = u_in
    cmd_out[:] = cmd_in
    cmd_out[C.C_ELEVON_TRIM] = 0.0
    if phase == C.PHASE_COAST:
        return
    mach, qdyn, alpha = loads[M.L_MACH], loads[M.L_DYNAMIC_PRESSURE], loads[M.L_ALPHA]
    s_ref, b_ref, c_ref = params[M.P_S_REF], params[M.P_B_REF], params[M.P_C_REF]
    x_cg, iyy = loads[M.L_X_CG], loads[M.L_IYY]
    canard = u_in[M.U_CANARD]
    # natural (body) pitching moment about the c.g., lift transfer included
    coeff = np.zeros(6)
    coeff[A.C_D] = _lk(meta, axes, limits, values, aero_tid[A.K_CD_BASIC], mach, alpha, 0.0)
    coeff[A.C_L] = _lk(meta, axes, limits, values, aero_tid[A.K_CL_BASIC], mach, alpha, 0.0)
    coeff[A.C_PITCH] = _lk(meta, axes, limits, values, aero_tid[A.K_CM_BASIC], mach, alpha, 0.0)
    use_canard = mach <= gnc[C.G_CANARD_MACH]
    if use_canard:
        coeff[A.C_D] += _lk(meta, axes, limits, values, aero_tid[A.K_CD_CA], mach, canard, alpha)
        coeff[A.C_L] += _lk(meta, axes, limits, values, aero_tid[A.K_CL_CA], mach, canard, alpha)
        coeff[A.C_PITCH] += _lk(meta, axes, limits, values, aero_tid[A.K_CM_CA], mach, canard, alpha)
    f, m = np.empty(3), np.empty(3)
    A.aero_forces_moments(coeff, qdyn, alpha, loads[M.L_BETA], s_ref, b_ref, c_ref, x_cg, f, m)
    p, r = x[M.X_RATE], x[M.X_RATE + 2]
    gyro = (loads[M.L_IZZ] - loads[M.L_IXX]) * p * r
    if use_canard:
        qdot0 = (m[1] + gyro) / iyy
        sa, ca = math.sin(alpha), math.cos(alpha)
        dcz = (-_lk(meta, axes, limits, values, gtid[D_CD_CA], mach, canard, alpha) * sa
               - _lk(meta, axes, limits, values, gtid[D_CL_CA], mach, canard, alpha) * ca)
        dm = qdyn * s_ref * (c_ref * _lk(meta, axes, limits, values, gtid[D_CM_CA], mach, canard, alpha) - dcz * x_cg)
        target = canard + trim_increment(qdot0, iyy, dm)
        u_out[M.U_CANARD] = limit_command(canard, target, gnc[C.G_MAX_STEP], -gnc[C.G_CANARD_LIMIT],
                                          gnc[C.G_CANARD_LIMIT])
    else:
        u_out[M.U_CANARD] = 0.0  # retracted above Mach 0.9
        eps = u_in[M.U_THRUST_ELEVATION]
        qdot0 = (m[1] + loads[M.L_M_THRUST + 1] + gyro) / iyy
        if gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST and gnc[C.G_ELEVON_TRIM_MAX] > 0.0:  # issue 12, robust law 6
            m_elevon, elevon_trim = robust_elevon_trim(-(m[1] + gyro), loads, u_in, params, gnc, meta, axes, limits,
                                                       values, aero_tid, gtid)
            cmd_out[C.C_ELEVON_TRIM] = elevon_trim
            qdot0 += m_elevon / iyy  # the thrust vector trims the rest; the rate INDI puts the elevons there
        dm = tvc_pitch_effectiveness(loads[M.L_THRUST], eps, x_cg, params[M.P_COT_AFT_OF_MRC])
        target = eps + trim_increment(qdot0, iyy, dm)
        u_out[M.U_THRUST_ELEVATION] = limit_command(eps, target, gnc[C.G_MAX_STEP], -gnc[C.G_TVC_LIMIT],
                                                    gnc[C.G_TVC_LIMIT])


@njit(cache=True)
def robust_elevon_trim(moment, loads, u_in, params, gnc, meta, axes, limits, values, aero_tid, gtid):
    """(elevon share of the trim moment [N m], its elevon deflection [rad]) of robust law 6 (trim.allocated_...).

    Cm_delta of both elevons with the lift transfer (eq 6.31-6.32) at their current deflections; the
    trim-drag curvature k from the secant of the tabulated elevon CD over 5 deg towards the trim side.
    """
    mach, alpha, qdyn, x_cg = loads[M.L_MACH], loads[M.L_ALPHA], loads[M.L_DYNAMIC_PRESSURE], loads[M.L_X_CG]
    s_ref, c_ref = params[M.P_S_REF], params[M.P_C_REF]
    sa, ca = math.sin(alpha), math.cos(alpha)
    d_el, d_er = u_in[M.U_ELEVON_LEFT], u_in[M.U_ELEVON_RIGHT]
    cm_delta = 0.0
    for dcm, dcd, dcl, d in ((D_CM_EL, D_CD_EL, D_CL_EL, d_el), (D_CM_ER, D_CD_ER, D_CL_ER, d_er)):
        cz = (-_lk(meta, axes, limits, values, gtid[dcd], mach, d, alpha) * sa
              - _lk(meta, axes, limits, values, gtid[dcl], mach, d, alpha) * ca)
        cm_delta += _lk(meta, axes, limits, values, gtid[dcm], mach, d, alpha) - cz * x_cg / c_ref
    if abs(cm_delta) < 1e-9 or qdyn <= 0.0:
        return 0.0, 0.0
    d0 = 5.0 * C.DEG * (1.0 if moment * cm_delta >= 0.0 else -1.0)
    k = (_lk(meta, axes, limits, values, aero_tid[A.K_CD_EL], mach, d0, alpha)
         - _lk(meta, axes, limits, values, aero_tid[A.K_CD_EL], mach, 0.0, alpha)
         + _lk(meta, axes, limits, values, aero_tid[A.K_CD_ER], mach, d0, alpha)
         - _lk(meta, axes, limits, values, aero_tid[A.K_CD_ER], mach, 0.0, alpha)) / (d0 * d0)
    m_elevon = allocated_elevon_trim_moment(moment, loads[M.L_THRUST], loads[M.L_X_CG] - params[M.P_COT_AFT_OF_MRC],
                                            qdyn, s_ref, c_ref, cm_delta, max(k, 0.0), gnc[C.G_ELEVON_TRIM_MAX])
    return m_elevon, m_elevon / (qdyn * s_ref * c_ref * cm_delta)


@njit(cache=True)
def stage_trim(t, x, u_in, cmd_in, phase, params, gnc, meta, axes, limits, values, aero_tid, prop_tid,
               mass_table, gtid, u_out, cmd_out):
    """Canard (M <= 0.9, eqs 6.35-6.38) or thrust-vector (eqs 6.39-6.42) trim of the natural pitch moment."""
    env, loads, fs = np.empty(M.E_SIZE), np.empty(M.L_SIZE), np.empty(FS_SIZE)
    _evaluate(t, x, u_in, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, fs)
    stage_trim_core(t, x, u_in, cmd_in, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                    prop_tid, mass_table, gtid, u_out, cmd_out)


@njit(cache=True)
def stage_attitude_guidance_core(t, x, u_in, cmd_in, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                                 prop_tid, mass_table, gtid, u_out, cmd_out):
    """The law of :func:`stage_attitude_guidance` on an evaluation (env, loads, fs) of the model at (x, u_in)."""
    u_out[:] = u_in
    cmd_out[:] = cmd_in
    altitude, speed = fs[FS_ALTITUDE], fs[FS_GROUND_SPEED]
    gamma, chi, lat = fs[FS_FLIGHT_PATH_ANGLE], fs[FS_HEADING], fs[FS_LATITUDE]
    mass = x[M.X_MASS]
    f_v, f_gamma, f_chi, lift, side, gravity = trajectory_forces(x, env, loads, fs)
    _, gdot0, cdot0 = trajectory_rates(f_v, f_gamma, f_chi, mass, speed, gamma, chi, fs[FS_RADIUS], lat,
                                       params[M.P_OMEGA_EARTH])
    cmd_out[C.C_GAMMADOT0] = gdot0
    cmd_out[C.C_CHIDOT0] = cdot0
    cmd_out[C.C_BETA_CMD] = 0.0
    if phase == C.PHASE_ASCENT:
        gamma_ref = gamma_reference(altitude, gnc)
        nu_gamma = gnc[C.G_K_GAMMA] * (gamma_ref - gamma)
        mach, qdyn, alpha = loads[M.L_MACH], loads[M.L_DYNAMIC_PRESSURE], loads[M.L_ALPHA]
        cl_alpha = (_lk(meta, axes, limits, values, gtid[D_CL_BASIC_A], mach, alpha, 0.0)
                    + _lk(meta, axes, limits, values, gtid[D_CL_EL_A], mach, u_in[M.U_ELEVON_LEFT], alpha)
                    + _lk(meta, axes, limits, values, gtid[D_CL_ER_A], mach, u_in[M.U_ELEVON_RIGHT], alpha))
        if mach <= gnc[C.G_CANARD_MACH]:
            cl_alpha += _lk(meta, axes, limits, values, gtid[D_CL_CA_A], mach, u_in[M.U_CANARD], alpha)
        cmd_out[C.C_GAMMA_REF] = gamma_ref
        gdot_inverted = gdot0
        if gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST:  # issue 12, robust law 1: hedge the elevon lift out
            trim = cmd_in[C.C_ELEVON_TRIM]  # the lift of the allocated elevon trim (law 6) stays in
            gdot_inverted = RB.hedged_flight_path_rate(gdot0, qdyn * params[M.P_S_REF] * (
                _lk(meta, axes, limits, values, aero_tid[A.K_CL_EL], mach, u_in[M.U_ELEVON_LEFT], alpha)
                + _lk(meta, axes, limits, values, aero_tid[A.K_CL_ER], mach, u_in[M.U_ELEVON_RIGHT], alpha)
                - _lk(meta, axes, limits, values, aero_tid[A.K_CL_EL], mach, trim, alpha)
                - _lk(meta, axes, limits, values, aero_tid[A.K_CL_ER], mach, trim, alpha)),
                mass, speed, fs[FS_BANK])
        cmd_out[C.C_ALPHA_CMD] = alpha_indi(alpha, nu_gamma, gdot_inverted, cl_alpha, qdyn, params[M.P_S_REF], mass,
                                            speed, fs[FS_BANK], gnc[C.G_ALPHA_MIN], gnc[C.G_ALPHA_MAX])
        inclination_cmd = R.commanded_inclination(altitude, gnc[C.G_TARGET_INCLINATION], gnc[C.G_H_PULL_UP],
                                                  gnc[C.G_DELTA_I0], gnc[C.G_STEEPNESS], gnc[C.G_X_HALF])
        near_vertex = abs(math.cos(inclination_cmd) / math.cos(lat)) > NEAR_VERTEX_SIN_HEADING
        if gnc[C.G_HEADING_GUIDANCE] > 0.5 and not near_vertex:
            heading_ref = heading_reference(altitude, lat, gnc, params[M.P_OMEGA_EARTH] * params[M.P_R_EARTH])
            nu_chi = gnc[C.G_K_CHI] * wrap_angle(heading_ref - chi)
            cmd_out[C.C_HEADING_REF] = heading_ref
            cmd_out[C.C_BANK_CMD] = bank_ndi(lift, side, fs[FS_BANK], mass, speed, gamma, chi, fs[FS_RADIUS], lat,
                                             gravity, nu_gamma, nu_chi, gnc[C.G_NU_GAMMA_WEIGHT])
        else:
            cmd_out[C.C_HEADING_REF] = chi
            cmd_out[C.C_BANK_CMD] = 0.0
    elif phase == C.PHASE_PULL_UP:
        cmd_out[C.C_GAMMA_REF] = gamma
        cmd_out[C.C_HEADING_REF] = chi
        a_ref = alpha_reference(altitude, gnc)
        cmd_out[C.C_ALPHA_CMD] = min(max(a_ref, gnc[C.G_ALPHA_MIN]), gnc[C.G_ALPHA_MAX])
        cmd_out[C.C_BANK_CMD] = 0.0
    else:
        cmd_out[C.C_GAMMA_REF] = gamma
        cmd_out[C.C_HEADING_REF] = chi
        cmd_out[C.C_ALPHA_CMD] = 0.0
        cmd_out[C.C_BANK_CMD] = 0.0
    if gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST and phase != C.PHASE_COAST:  # issue 12, robust laws 3 and 4
        cmd_out[C.C_ALPHA_CMD] = robust_alpha_command(phase, cmd_out[C.C_ALPHA_CMD], loads, u_in, params, gnc, meta,
                                                      axes, limits, values, aero_tid, gtid)


@njit(cache=True)
def robust_alpha_command(phase, alpha_cmd, loads, u_in, params, gnc, meta, axes, limits, values, aero_tid, gtid):
    """Robust laws 3 (alpha reference limiter) and 4 (thrust-vector saturation hedge) of gnc.robust."""
    mach, alpha = loads[M.L_MACH], loads[M.L_ALPHA]
    max_error = gnc[C.G_ALPHA_ERROR_ASCENT] if phase == C.PHASE_ASCENT else gnc[C.G_ALPHA_ERROR_PULL_UP]
    cmd = RB.limited_alpha_command(alpha, alpha_cmd, max_error)
    eps = u_in[M.U_THRUST_ELEVATION]
    if mach > gnc[C.G_CANARD_MACH] and abs(eps) >= gnc[C.G_TVC_LIMIT] - gnc[C.G_TVC_MARGIN]:
        da = 0.25 * C.DEG
        slope = RB.natural_pitch_moment_slope(
            _lk(meta, axes, limits, values, aero_tid[A.K_CM_BASIC], mach, alpha + da, 0.0),
            _lk(meta, axes, limits, values, aero_tid[A.K_CM_BASIC], mach, alpha - da, 0.0), da,
            _lk(meta, axes, limits, values, gtid[D_CL_BASIC_A], mach, alpha, 0.0), alpha, loads[M.L_X_CG],
            params[M.P_C_REF])
        elevon = 0.5 * (u_in[M.U_ELEVON_LEFT] + u_in[M.U_ELEVON_RIGHT])
        cmd = RB.saturation_hedged_alpha(alpha, cmd, eps, gnc[C.G_TVC_LIMIT], gnc[C.G_TVC_MARGIN],
                                         1.0 if slope >= 0.0 else -1.0, elevon,
                                         gnc[C.G_ELEVON_TRIM_SHARE] * gnc[C.G_ELEVON_LIMIT])
    return cmd


@njit(cache=True)
def stage_attitude_guidance(t, x, u_in, cmd_in, phase, params, gnc, meta, axes, limits, values, aero_tid, prop_tid,
                            mass_table, gtid, u_out, cmd_out):
    """Commanded alpha (INDI, eq 6.21b; or the pull-up reference), bank (NDI, eq 6.48) and sideslip (0)."""
    env, loads, fs = np.empty(M.E_SIZE), np.empty(M.L_SIZE), np.empty(FS_SIZE)
    _evaluate(t, x, u_in, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, fs)
    stage_attitude_guidance_core(t, x, u_in, cmd_in, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                                 prop_tid, mass_table, gtid, u_out, cmd_out)


@njit(cache=True)
def vertical_frame_rate_in_body(x, fs, params):
    """Rotation rate of the local vertical frame w.r.t. inertial space, in body axes (Earth rate + transport rate)."""
    lat = fs[FS_LATITUDE]
    r = fs[FS_RADIUS]
    omega = params[M.P_OMEGA_EARTH]
    vn, ve = fs[FS_VELOCITY_NORTH], fs[FS_VELOCITY_EAST]
    # in NED axes: Earth rotation [w cos(lat), 0, -w sin(lat)] plus transport [ve/r, -vn/r, -ve tan(lat)/r]
    w_ned = np.array([omega * math.cos(lat) + ve / r, -vn / r, -omega * math.sin(lat) - ve * math.tan(lat) / r])
    rn = x[0:3] / math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
    east = np.cross(np.array([0.0, 0.0, 1.0]), rn)
    ne = math.sqrt(east[0] ** 2 + east[1] ** 2 + east[2] ** 2)
    east = east / ne if ne > 1e-12 else np.array([0.0, 1.0, 0.0])
    north = np.cross(rn, east)
    w_i = w_ned[0] * north + w_ned[1] * east - w_ned[2] * rn
    c_i_b = matrix_from_quaternion(x[6:10])
    out = np.empty(3)
    for k in range(3):
        out[k] = c_i_b[0, k] * w_i[0] + c_i_b[1, k] * w_i[1] + c_i_b[2, k] * w_i[2]
    return out


@njit(cache=True)
def stage_rates_core(t, x, u_in, cmd_in, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                     prop_tid, mass_table, gtid, u_out, cmd_out):
    """The law of :func:`stage_rates` on an evaluation (env, loads, fs) of the model at (x, u_in)."""
    u_out[:] = u_in
    cmd_out[:] = cmd_in
    if phase == C.PHASE_ASCENT:
        kb, ka, ks = gnc[C.G_K_BANK_1], gnc[C.G_K_ALPHA_1], gnc[C.G_K_BETA_1]
    else:
        kb, ka, ks = gnc[C.G_K_BANK_2], gnc[C.G_K_ALPHA_2], gnc[C.G_K_BETA_2]
    if gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST and phase == C.PHASE_ASCENT:  # issue 12, robust law 2: K_alpha(q)
        ka = RB.q_scheduled_gain(ka, loads[M.L_DYNAMIC_PRESSURE], gnc[C.G_Q_SCHEDULE_REF], gnc[C.G_GAIN_FLOOR])
    alpha, beta, bank = loads[M.L_ALPHA], loads[M.L_BETA], fs[FS_BANK]
    nu_bank = kb * wrap_angle(cmd_in[C.C_BANK_CMD] - bank)
    nu_alpha = ka * (cmd_in[C.C_ALPHA_CMD] - alpha)
    nu_beta = ks * (cmd_in[C.C_BETA_CMD] - beta)
    rates = body_rate_command(nu_bank, nu_alpha, nu_beta, alpha, beta, bank, fs[FS_FLIGHT_PATH_ANGLE],
                              cmd_in[C.C_GAMMADOT0], cmd_in[C.C_CHIDOT0], vertical_frame_rate_in_body(x, fs, params))
    cmd_out[C.C_P_CMD] = rates[0]
    cmd_out[C.C_Q_CMD] = rates[1]
    cmd_out[C.C_R_CMD] = rates[2]


@njit(cache=True)
def stage_rates(t, x, u_in, cmd_in, phase, params, gnc, meta, axes, limits, values, aero_tid, prop_tid,
                mass_table, gtid, u_out, cmd_out):
    """Commanded body rates by NDI (eqs 6.23-6.27), gains of eq 6.50a in the ascent, 6.50b after."""
    env, loads, fs = np.empty(M.E_SIZE), np.empty(M.L_SIZE), np.empty(FS_SIZE)
    _evaluate(t, x, u_in, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, fs)
    stage_rates_core(t, x, u_in, cmd_in, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                     prop_tid, mass_table, gtid, u_out, cmd_out)


@njit(cache=True)
def stage_deflections_core(t, x, u_in, cmd_in, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                           prop_tid, mass_table, gtid, u_out, cmd_out):
    """The law of :func:`stage_deflections` on an evaluation (env, loads, fs) of the model at (x, u_in)."""
    u_out[:] = u_in
    cmd_out[:] = cmd_in
    omega = x[M.X_RATE:M.X_RATE + 3]
    inertia = np.array([loads[M.L_IXX], loads[M.L_IYY], loads[M.L_IZZ]])
    omegadot0 = np.empty(3)
    h = inertia * omega
    gyro = np.array([omega[1] * h[2] - omega[2] * h[1], omega[2] * h[0] - omega[0] * h[2],
                     omega[0] * h[1] - omega[1] * h[0]])
    for k in range(3):
        moment = loads[M.L_M_AERO + k] + loads[M.L_M_THRUST + k] + loads[M.L_M_RCS + k]
        omegadot0[k] = (moment - gyro[k]) / inertia[k]
    nu = np.array([gnc[C.G_K_P] * (cmd_in[C.C_P_CMD] - omega[0]), gnc[C.G_K_Q] * (cmd_in[C.C_Q_CMD] - omega[1]),
                   gnc[C.G_K_R] * (cmd_in[C.C_R_CMD] - omega[2])])
    qdyn = loads[M.L_DYNAMIC_PRESSURE]
    s_ref, b_ref, c_ref = params[M.P_S_REF], params[M.P_B_REF], params[M.P_C_REF]
    if phase == C.PHASE_COAST:
        du = indi_increment(rcs_effectiveness(qdyn, s_ref, b_ref, c_ref), inertia, nu, omegadot0)
        for k in range(3):
            u_out[M.U_RCS_X + k] = u_in[M.U_RCS_X + k] + du[k]
        if gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST:  # issue 12, robust law 5: surfaces back to neutral
            for k in (M.U_ELEVON_LEFT, M.U_ELEVON_RIGHT, M.U_RUDDER):
                u_out[k] = RB.neutral_surface(u_in[k], gnc[C.G_MAX_STEP])
        return
    mach, alpha = loads[M.L_MACH], loads[M.L_ALPHA]
    d_el, d_er, d_r = u_in[M.U_ELEVON_LEFT], u_in[M.U_ELEVON_RIGHT], u_in[M.U_RUDDER]
    eff = surface_effectiveness(
        qdyn, s_ref, b_ref, c_ref, loads[M.L_X_CG], alpha,
        _lk(meta, axes, limits, values, gtid[D_ROLL_EL], mach, d_el, alpha),
        _lk(meta, axes, limits, values, gtid[D_ROLL_ER], mach, d_er, alpha),
        _lk(meta, axes, limits, values, gtid[D_ROLL_RU], mach, d_r, alpha),
        _lk(meta, axes, limits, values, gtid[D_CM_EL], mach, d_el, alpha),
        _lk(meta, axes, limits, values, gtid[D_CM_ER], mach, d_er, alpha),
        _lk(meta, axes, limits, values, gtid[D_CN_RU], mach, d_r, alpha),
        _lk(meta, axes, limits, values, gtid[D_CY_RU], mach, d_r, alpha),
        _lk(meta, axes, limits, values, gtid[D_CD_EL], mach, d_el, alpha),
        _lk(meta, axes, limits, values, gtid[D_CD_ER], mach, d_er, alpha),
        _lk(meta, axes, limits, values, gtid[D_CL_EL], mach, d_el, alpha),
        _lk(meta, axes, limits, values, gtid[D_CL_ER], mach, d_er, alpha))
    du = indi_increment(eff, inertia, nu, omegadot0)
    step = gnc[C.G_MAX_STEP]
    if phase == C.PHASE_PULL_UP:
        step = min(step, pull_up_max_step(step, qdyn, gnc[C.G_Q_LIMIT]))
    u_out[M.U_ELEVON_LEFT] = limit_command(d_el, d_el + du[0], step, -gnc[C.G_ELEVON_LIMIT], gnc[C.G_ELEVON_LIMIT])
    u_out[M.U_ELEVON_RIGHT] = limit_command(d_er, d_er + du[1], step, -gnc[C.G_ELEVON_LIMIT], gnc[C.G_ELEVON_LIMIT])
    u_out[M.U_RUDDER] = limit_command(d_r, d_r + du[2], step, -gnc[C.G_RUDDER_LIMIT], gnc[C.G_RUDDER_LIMIT])
    for k in range(3):
        u_out[M.U_RCS_X + k] = 0.0


@njit(cache=True)
def stage_deflections(t, x, u_in, cmd_in, phase, params, gnc, meta, axes, limits, values, aero_tid, prop_tid,
                      mass_table, gtid, u_out, cmd_out):
    """Elevon and rudder commands by INDI (eqs 6.28-6.34, limits 6.43); RCS coefficients in the coast (6.44-6.46)."""
    env, loads, fs = np.empty(M.E_SIZE), np.empty(M.L_SIZE), np.empty(FS_SIZE)
    _evaluate(t, x, u_in, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, fs)
    stage_deflections_core(t, x, u_in, cmd_in, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                           prop_tid, mass_table, gtid, u_out, cmd_out)


@njit(cache=True)
def gnc_update(t, x, u_held, phase, params, gnc, meta, axes, limits, values, aero_tid, prop_tid, mass_table, gtid,
               u_new, cmd):
    """The whole chain of one update instant (the fast path's call).

    The same stage laws in the same order as the Diagram's five systems; the vehicle model is
    evaluated once per distinct actuator vector (after the throttle, after the trim; the alpha/bank,
    rate and surface stages do not change the actuators before the last of them), which gives the
    same numbers as the five separate evaluations of the Diagram.
    """
    env, loads, fs = np.empty(M.E_SIZE), np.empty(M.L_SIZE), np.empty(FS_SIZE)
    u_a, u_b = np.empty(M.U_SIZE), np.empty(M.U_SIZE)
    c_a, c_b = np.zeros(C.C_SIZE), np.zeros(C.C_SIZE)
    _evaluate(t, x, u_held, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, fs)
    stage_throttle_core(t, x, u_held, c_a, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                        prop_tid, mass_table, gtid, u_a, c_b)
    _evaluate(t, x, u_a, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, fs)
    stage_trim_core(t, x, u_a, c_b, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                    prop_tid, mass_table, gtid, u_b, c_a)
    _evaluate(t, x, u_b, params, meta, axes, limits, values, aero_tid, prop_tid, mass_table, env, loads, fs)
    stage_attitude_guidance_core(t, x, u_b, c_a, phase, env, loads, fs, params, gnc, meta, axes, limits, values,
                                 aero_tid, prop_tid, mass_table, gtid, u_a, c_b)
    stage_rates_core(t, x, u_a, c_b, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                     prop_tid, mass_table, gtid, u_b, c_a)
    stage_deflections_core(t, x, u_b, c_a, phase, env, loads, fs, params, gnc, meta, axes, limits, values, aero_tid,
                           prop_tid, mass_table, gtid, u_new, cmd)
