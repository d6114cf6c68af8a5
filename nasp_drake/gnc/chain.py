"""The G&C chain of one update instant, as five stage laws (thesis Fig 7.5).

Order within an instant: throttle (guidance, INDI) -> trim (canard or TVC, INDI) -> angle of
attack and bank (guidance, INDI / NDI) -> body-rate commands (NDI) -> surface or RCS commands
(INDI). Each stage reads the actuator vector as left by the previous one (``u_in``; the first
stage gets the held commands of the last update, the INDI ``u0``), re-evaluates the vehicle
model with it where the thesis does, and writes ``u_out`` and the command/diagnostics vector
``cmd_out`` (layout.C_*). The Drake systems in nasp_drake.systems.gnc are the design card's:
throttle and alpha/bank guidance, trim, and attitude control (:func:`stage_attitude_control`: the
rate and surface laws on one evaluation); the fast path calls all five laws in this order. The
phase (layout.PHASE_*) is latched: it only advances.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..runtime.jit import copy_into, entry_kernel, flat_kernel, kernel, typed_slots

from ..model.flight_state import (FS_ALTITUDE, FS_BANK, FS_FLIGHT_PATH_ANGLE, FS_GROUND_SPEED, FS_HEADING,
                                  FS_LATITUDE, FS_RADIUS, FS_SIZE, FS_VELOCITY_EAST, FS_VELOCITY_NORTH,
                                  flight_state_kernel)
from ..model.vehicle import aerodynamics as A
from ..model.vehicle import bundle as V
from ..model.vehicle import model as M
from . import layout as C
from .attitude import (SolveScratch, body_rate_command_trig, indi_increment_into, limit_command, new_solve_scratch,
                       pull_up_max_step, rcs_effectiveness, surface_effectiveness_trig)
from .guidance import (alpha_indi_trig, bank_ndi_trig, max_speed, throttle_indi_trig, trajectory_rates_trig,
                       velocity_virtual_control, wrap_angle)
from . import reference as R
from . import robust as RB
from .trim import allocated_elevon_trim_moment, tvc_pitch_effectiveness_cos, trim_increment

#: Near the highest latitude of the target orbit (inertial heading within 10 deg of east) the heading law
#: of eqs 5.24-5.29 becomes ill-conditioned: its reference heading changes ever faster with latitude and
#: the bank law (eq 6.48) answers with ever larger banks (seen: 56 deg, then loss of control). There the
#: heading no longer steers the inclination, so the heading guidance hands over to wings level, and the
#: vehicle follows its own great circle through the vertex.
NEAR_VERTEX_SIN_HEADING = math.cos(math.radians(10.0))


@kernel
def gamma_reference(altitude, gnc):
    """Reference flight-path angle of the packed decision vector (gnc.reference, eq 7.8)."""
    n = C.N_GAMMA_NODES
    return R.gamma_reference(altitude, gnc[C.G_GAMMA_H:C.G_GAMMA_H + n], gnc[C.G_GAMMA:C.G_GAMMA + n],
                             gnc[C.G_GAMMA_D:C.G_GAMMA_D + n])


@kernel
def alpha_reference(altitude, gnc):
    """Reference angle of attack from the pull-up to the cut-off (gnc.reference, eq 7.8)."""
    n = C.N_ALPHA_NODES
    return R.alpha_reference(altitude, gnc[C.G_ALPHA_H:C.G_ALPHA_H + n], gnc[C.G_ALPHA:C.G_ALPHA + n],
                             gnc[C.G_ALPHA_D:C.G_ALPHA_D + n])


@kernel
def heading_reference(altitude, latitude, gnc, equatorial_surface_speed):
    """Reference ground heading for the target inclination plus the deviation of eqs 5.26-5.29."""
    return R.commanded_heading(altitude, latitude, gnc[C.G_TARGET_INCLINATION], gnc[C.G_H_PULL_UP],
                               gnc[C.G_DELTA_I0], gnc[C.G_STEEPNESS], gnc[C.G_X_HALF], gnc[C.G_TARGET_SPEED],
                               equatorial_surface_speed)


@kernel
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


_ASCENT, _PULL_UP, _COAST, _ABANDONED = C.PHASE_ASCENT, C.PHASE_PULL_UP, C.PHASE_COAST, C.PHASE_ABANDONED


@kernel
def energy_pull_up_phase(previous_phase, t, x, env, params, gnc, mark_time, mark_deficit):
    """Latched phase under robust law 14 (GncSettings.pull_up_rule = "energy"), with its progress check.

    Pull-up once the inertial speed reaches robust.minimum_pull_up_speed at or above the lowest pull-up altitude;
    ``mark_time`` / ``mark_deficit``: the instant and the speed deficit V_min(gamma = 0) - V of the last check
    (mark_time < 0: none yet). Returns (phase, mark_time, mark_deficit); PHASE_ABANDONED when the deficit would close only after
    the horizon.
    """
    altitude = env[M.E_ALTITUDE]
    if altitude >= gnc[C.G_H_CUTOFF]:
        return max(_COAST, previous_phase), mark_time, mark_deficit
    if previous_phase != C.PHASE_ASCENT:
        return previous_phase, mark_time, mark_deficit
    r0, r1, r2 = x[M.X_POSITION], x[M.X_POSITION + 1], x[M.X_POSITION + 2]
    v0, v1, v2 = x[M.X_VELOCITY], x[M.X_VELOCITY + 1], x[M.X_VELOCITY + 2]
    radius = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    speed = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    sin_gamma = (r0 * v0 + r1 * v1 + r2 * v2) / max(radius * speed, 1e-9)
    gamma = math.asin(min(max(sin_gamma, -1.0), 1.0))
    omega = params[M.P_OMEGA_EARTH]
    a0, a1 = v0 + omega * r1, v1 - omega * r0  # air-relative velocity v_I - omega x r_I
    qdyn = 0.5 * env[M.E_DENSITY] * (a0 * a0 + a1 * a1 + v2 * v2)
    g0, g1, g2 = env[M.E_GRAVITY], env[M.E_GRAVITY + 1], env[M.E_GRAVITY + 2]
    impulse = RB.pull_up_lift_impulse(qdyn, params[M.P_S_REF], gnc[C.G_ALPHA], env[M.E_TEMPERATURE],
                                      math.sqrt(g0 * g0 + g1 * g1 + g2 * g2), x[M.X_MASS])
    mu = params[M.P_MU]
    target_radius = mu / (gnc[C.G_TARGET_SPEED] * gnc[C.G_TARGET_SPEED])  # V_circ(r_t) = sqrt(mu / r_t)
    if speed >= RB.minimum_pull_up_speed(radius, target_radius, mu, gamma, impulse) and (
            altitude >= gnc[C.G_PULL_UP_ALTITUDE_MIN]):
        return _PULL_UP, mark_time, mark_deficit
    # progress is measured on the level requirement (gamma = 0): the climb angle of the early ascent (20-30 deg)
    # lowers V_min by kilometres per second, and its decline to the cruise angle is no loss of speed
    deficit = RB.minimum_pull_up_speed(radius, target_radius, mu, 0.0, impulse) - speed
    if mark_time < 0.0:
        return _ASCENT, t, deficit
    if t - mark_time >= gnc[C.G_PULL_UP_CHECK_PERIOD] - 1e-9:
        if RB.cannot_reach_pull_up(deficit, mark_deficit, t - mark_time, t, gnc[C.G_PULL_UP_HORIZON]):
            return _ABANDONED, t, deficit
        return _ASCENT, t, deficit
    return _ASCENT, mark_time, mark_deficit


@flat_kernel
def phase_switch_share(t, x, u_held, phase, params, gnc, veh, ev):
    """Robust law 16: the share of the coming update period flown after the next phase switch, in [0, 1).

    The pull-up begins at the first update above the pull-up altitude with law 7's minimum speed reached, and
    the coast at the first update above the cut-off altitude (thesis Fig 6.9), so each switch moves in whole
    periods as a decision changes, and with it the alpha command's step to the pull-up node and the gains of eq
    6.50b, or the coast's surfaces driven to neutral and its RCS. In the last update before a switch its
    instant is located inside the coming period: for the pull-up tau is the later of (h_pull_up - h) / hdot and
    (V_min - V) / Vdot (inertial speed, Vdot from the model at the held commands), for the coast
    (h_cutoff - h) / hdot; that update's commands are then those of this phase's chain moved by 1 - tau / period
    toward those of the next phase's chain (:func:`blend_next_phase`), as law 13 does for the engine at the
    cut-off. 0 where no switch falls inside the coming period, with the thesis laws, and for the pull-up under
    law 14's energy rule. ``ev`` is scratch (its model evaluation is overwritten).
    """
    if gnc[C.G_CONTROL_LAW] != C.LAW_ROBUST or phase > C.PHASE_PULL_UP:
        return 0.0
    if phase == C.PHASE_ASCENT and gnc[C.G_PULL_UP_RULE] == C.RULE_ENERGY:
        return 0.0
    r0, r1, r2 = x[M.X_POSITION], x[M.X_POSITION + 1], x[M.X_POSITION + 2]
    v0, v1, v2 = x[M.X_VELOCITY], x[M.X_VELOCITY + 1], x[M.X_VELOCITY + 2]
    radius = math.sqrt(r0 ** 2 + r1 ** 2 + r2 ** 2)
    altitude = radius - params[M.P_R_EARTH]
    period = gnc[C.G_UPDATE_PERIOD]
    switch_altitude = gnc[C.G_H_PULL_UP] if phase == C.PHASE_ASCENT else gnc[C.G_H_CUTOFF]
    tau = 0.0
    if altitude < switch_altitude:
        climb = (r0 * v0 + r1 * v1 + r2 * v2) / radius  # the radial speed: the Earth's rotation adds none
        if climb <= 0.0:
            return 0.0
        tau = (switch_altitude - altitude) / climb
        if tau >= period:
            return 0.0
    elif phase == C.PHASE_PULL_UP:
        return 0.0  # above the cut-off altitude the coast has begun (phase_for)
    if phase == C.PHASE_ASCENT:
        speed = math.sqrt(v0 ** 2 + v1 ** 2 + v2 ** 2)
        if not RB.pull_up_allowed(speed, gnc[C.G_PULL_UP_SPEED_MIN]):
            M.environment_kernel(x, params, ev.env)
            M.plant_derivatives(x, u_held, ev.env, params, veh, ev.point, ev.loads, ev.xdot)
            rate = (v0 * ev.xdot[M.X_VELOCITY] + v1 * ev.xdot[M.X_VELOCITY + 1]
                    + v2 * ev.xdot[M.X_VELOCITY + 2]) / speed
            if rate <= 0.0:
                return 0.0
            tau = max(tau, (gnc[C.G_PULL_UP_SPEED_MIN] - speed) / rate)
            if tau >= period:
                return 0.0
    return 1.0 - tau / period


class Evaluation(NamedTuple):
    """Scratch of the G&C chain: one evaluation of the model (env, loads, flight state, table point) and work vectors.

    Built once (:func:`new_evaluation`) and reused at every instant: the stage kernels allocate nothing.
    """

    env: np.ndarray  # (model.E_SIZE) environment at x
    loads: np.ndarray  # (model.L_SIZE) loads at (x, u)
    fs: np.ndarray  # (flight_state.FS_SIZE) flight state at (t, x)
    point: V.AeroPoint  # located table coordinates and partial sums of the loads
    vectors: np.ndarray  # (W_SIZE, 3) work vectors of the stage laws (W_*)
    u_a: np.ndarray  # (model.U_SIZE) actuators between stages
    u_b: np.ndarray
    c_a: np.ndarray  # (layout.C_SIZE) commands between stages
    c_b: np.ndarray
    solve: SolveScratch  # the INDI solve of the surface / RCS stage
    trig: np.ndarray  # (T_SIZE) trigonometry of the instant's angles, each beside its angle (:func:`cos_sin`)
    u_c: np.ndarray  # (model.U_SIZE) the pull-up chain's commands of a blended update (robust law 16)
    c_c: np.ndarray  # (layout.C_SIZE) and its commands
    xdot: np.ndarray  # (model.X_SIZE) the state derivative law 16 predicts the speed from


W_INERTIA, W_OMEGADOT0, W_NU, W_FRAME_RATE, W_INCREMENT, W_SIZE = range(6)
#: Evaluation.trig: (angle, cos, sin) of the flight-path angle, heading, latitude, bank, -alpha, beta, then
#: (angle, tan) of the flight-path angle and the latitude. The stage laws of one instant read the same
#: angles many times; each is computed once (the same calls on the same angles: the same bits).
# typed slots (runtime.jit.typed_slots): one compiled cos_sin and one tan_of for all the angles
T_GAMMA, T_CHI, T_LATITUDE, T_BANK, T_MINUS_ALPHA, T_BETA = typed_slots(*range(0, 18, 3))
T_TAN_GAMMA, T_TAN_LATITUDE = typed_slots(18, 20)
T_SIZE = 22


@kernel
def cos_sin(trig, slot, angle):
    """(cos, sin) of ``angle``, computed unless ``trig[slot]`` already holds that angle."""
    if trig[slot] != angle:
        trig[slot], trig[slot + 1], trig[slot + 2] = angle, math.cos(angle), math.sin(angle)
    return trig[slot + 1], trig[slot + 2]


@kernel
def tan_of(trig, slot, angle):
    """tan(angle), computed unless ``trig[slot]`` already holds that angle."""
    if trig[slot] != angle:
        trig[slot], trig[slot + 1] = angle, math.tan(angle)
    return trig[slot + 1]


@njit(cache=True)
def new_evaluation():
    """A fresh :class:`Evaluation` scratch."""
    return Evaluation(np.zeros(M.E_SIZE), np.zeros(M.L_SIZE), np.zeros(FS_SIZE), V.new_aero_point_kernel(),
                      np.zeros((W_SIZE, 3)), np.zeros(M.U_SIZE), np.zeros(M.U_SIZE), np.zeros(C.C_SIZE),
                      np.zeros(C.C_SIZE), new_solve_scratch(), np.full(T_SIZE, np.nan), np.zeros(M.U_SIZE),
                      np.zeros(C.C_SIZE), np.zeros(M.X_SIZE))


@kernel
def evaluate_flight_state(t, x, params, ev):
    """Flight state of the instant into ev.fs."""
    angle = params[M.P_EARTH_ANGLE_AT_T0] + params[M.P_OMEGA_EARTH] * t
    flight_state_kernel(x[M.X_POSITION:M.X_POSITION + 3], x[M.X_VELOCITY:M.X_VELOCITY + 3],
                        x[M.X_QUAT:M.X_QUAT + 4], angle, params[M.P_OMEGA_EARTH], ev.fs)


@kernel
def evaluate_model(t, x, u, params, veh, ev):
    """Environment, loads and flight state at (t, x, u) into ev (the model evaluation each stage reads)."""
    M.environment_kernel(x, params, ev.env)
    M.vehicle_loads(x, u, ev.env, params, veh, ev.point, ev.loads)
    evaluate_flight_state(t, x, params, ev)


@kernel
def _only_engine_canard_changed(u_old, u_new):
    return (u_old[M.U_ELEVON_LEFT] == u_new[M.U_ELEVON_LEFT] and u_old[M.U_ELEVON_RIGHT] == u_new[M.U_ELEVON_RIGHT]
            and u_old[M.U_RUDDER] == u_new[M.U_RUDDER])


@kernel
def reevaluate_model(t, x, u_old, u_new, params, veh, ev):
    """ev evaluated at (t, x, u_old) -> at (t, x, u_new): only the canard, engine, thrust-vector and RCS terms
    when the elevons and rudder are unchanged (the throttle and trim stages), else a full evaluation."""
    if _only_engine_canard_changed(u_old, u_new):
        M.engine_canard_loads(x, u_new, params, veh, ev.point, ev.loads)
    else:
        evaluate_model(t, x, u_new, params, veh, ev)


@kernel
def _local_axes(x):
    """Unit radial, east and north vectors in I at x (spherical Earth), as 9 floats (np.cross's arithmetic)."""
    r0, r1, r2 = x[M.X_POSITION], x[M.X_POSITION + 1], x[M.X_POSITION + 2]
    norm = math.sqrt(r0 ** 2 + r1 ** 2 + r2 ** 2)
    rn0, rn1, rn2 = r0 / norm, r1 / norm, r2 / norm
    # east = [0, 0, 1] x rn
    e0 = 0.0 * rn2 - 1.0 * rn1
    e1 = 1.0 * rn0 - 0.0 * rn2
    e2 = 0.0 * rn1 - 0.0 * rn0
    ne = math.sqrt(e0 ** 2 + e1 ** 2 + e2 ** 2)
    if ne > 1e-12:
        e0, e1, e2 = e0 / ne, e1 / ne, e2 / ne
    else:
        e0, e1, e2 = 0.0, 1.0, 0.0
    # north = rn x east
    n0 = rn1 * e2 - rn2 * e1
    n1 = rn2 * e0 - rn0 * e2
    n2 = rn0 * e1 - rn1 * e0
    return rn0, rn1, rn2, e0, e1, e2, n0, n1, n2


@kernel
def trajectory_forces(x, env, loads, fs, trig):
    """(F_V, F_gamma up, F_chi right) of all forces in TG, and the lift-like and side-like
    non-gravitational forces of the aerodynamic frame at zero bank (for the bank law)."""
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = M.quaternion_matrix(
        x[M.X_QUAT], x[M.X_QUAT + 1], x[M.X_QUAT + 2], x[M.X_QUAT + 3])
    fb0 = loads[M.L_F_AERO] + loads[M.L_F_THRUST]
    fb1 = loads[M.L_F_AERO + 1] + loads[M.L_F_THRUST + 1]
    fb2 = loads[M.L_F_AERO + 2] + loads[M.L_F_THRUST + 2]
    mass = x[M.X_MASS]
    fi0 = c00 * fb0 + c01 * fb1 + c02 * fb2 + mass * env[M.E_GRAVITY]
    fi1 = c10 * fb0 + c11 * fb1 + c12 * fb2 + mass * env[M.E_GRAVITY + 1]
    fi2 = c20 * fb0 + c21 * fb1 + c22 * fb2 + mass * env[M.E_GRAVITY + 2]
    rn0, rn1, rn2, e0, e1, e2, n0, n1, n2 = _local_axes(x)
    gamma, chi = fs[FS_FLIGHT_PATH_ANGLE], fs[FS_HEADING]
    # trajectory axes in I, from the local north-east-down axes rebuilt from r (spherical Earth); down = -rn
    d0, d1, d2 = -rn0, -rn1, -rn2
    cg, sg = cos_sin(trig, T_GAMMA, gamma)
    cc, sc = cos_sin(trig, T_CHI, chi)
    h0, h1, h2 = cc * n0 + sc * e0, cc * n1 + sc * e1, cc * n2 + sc * e2
    xt0, xt1, xt2 = cg * h0 - sg * d0, cg * h1 - sg * d1, cg * h2 - sg * d2
    yt0, yt1, yt2 = -sc * n0 + cc * e0, -sc * n1 + cc * e1, -sc * n2 + cc * e2
    zt0, zt1, zt2 = sg * h0 + cg * d0, sg * h1 + cg * d1, sg * h2 + cg * d2
    f_v = fi0 * xt0 + fi1 * xt1 + fi2 * xt2
    f_chi = fi0 * yt0 + fi1 * yt1 + fi2 * yt2
    f_gamma = -(fi0 * zt0 + fi1 * zt1 + fi2 * zt2)
    # rows 1 and 2 of C_A_B = C_z(beta) C_y(-alpha) (eq 3.18), frames.mat3_mul's arithmetic
    alpha, beta = loads[M.L_ALPHA], loads[M.L_BETA]
    ca, sa = cos_sin(trig, T_MINUS_ALPHA, -alpha)
    cb, sb = cos_sin(trig, T_BETA, beta)
    m10 = -sb * ca + cb * 0.0 + 0.0 * sa
    m11 = -sb * 0.0 + cb * 1.0 + 0.0 * 0.0
    m12 = -sb * -sa + cb * 0.0 + 0.0 * ca
    m20 = 0.0 * ca + 0.0 * 0.0 + 1.0 * sa
    m21 = 0.0 * 0.0 + 0.0 * 1.0 + 1.0 * 0.0
    m22 = 0.0 * -sa + 0.0 * 0.0 + 1.0 * ca
    fa1 = m10 * fb0 + m11 * fb1 + m12 * fb2
    fa2 = m20 * fb0 + m21 * fb1 + m22 * fb2
    gravity = -(env[M.E_GRAVITY] * rn0 + env[M.E_GRAVITY + 1] * rn1 + env[M.E_GRAVITY + 2] * rn2)
    return f_v, f_gamma, f_chi, -fa2, fa1, gravity


@kernel
def _trajectory_rates(f_v, f_gamma, f_chi, mass, speed, fs, omega, trig):
    """guidance.trajectory_rates at the flight state ``fs``, its trigonometry from the instant's ``trig``."""
    gamma, chi, lat = fs[FS_FLIGHT_PATH_ANGLE], fs[FS_HEADING], fs[FS_LATITUDE]
    cg, sg = cos_sin(trig, T_GAMMA, gamma)
    cc, sc = cos_sin(trig, T_CHI, chi)
    cd, sd = cos_sin(trig, T_LATITUDE, lat)
    return trajectory_rates_trig(f_v, f_gamma, f_chi, mass, speed, cg, sg, cc, sc, tan_of(trig, T_TAN_GAMMA, gamma),
                                 fs[FS_RADIUS], cd, sd, tan_of(trig, T_TAN_LATITUDE, lat), omega)


@flat_kernel
def stage_throttle_core(t, x, u_in, cmd_in, phase, ev, params, gnc, veh, u_out, cmd_out):
    """The law of :func:`stage_throttle` on an evaluation (env, loads, fs) of the model at (x, u_in)."""
    env, loads, fs = ev.env, ev.loads, ev.fs
    copy_into(u_out, u_in)
    copy_into(cmd_out, cmd_in)
    cmd_out[C.C_PHASE] = phase
    if phase == C.PHASE_COAST:
        u_out[M.U_EQUIVALENCE_RATIO] = 0.0
        return
    speed = fs[FS_GROUND_SPEED]
    v_max = max_speed(env[M.E_DENSITY], gnc[C.G_Q_LIMIT], gnc[C.G_HEAT_LIMIT], params[M.P_NOSE_RADIUS])
    trig = ev.trig
    f_v, f_gamma, f_chi, _, _, gravity = trajectory_forces(x, env, loads, fs, trig)
    # The thesis caps dV/dt at 9.2 m/s^2 for the 1 g0 axial limit, which holds in level flight only:
    # climbing at gamma, dV/dt = (T - D)/m - g sin(gamma), so the axial load is kept below the same
    # 9.2 m/s^2 by capping dV/dt at 9.2 - g sin(gamma).
    nu_v = velocity_virtual_control(speed, v_max, gnc[C.G_K_V],
                                    gnc[C.G_NU_V_CAP] - gravity * cos_sin(trig, T_GAMMA, fs[FS_FLIGHT_PATH_ANGLE])[1])
    vdot0, _, _ = _trajectory_rates(f_v, f_gamma, f_chi, x[M.X_MASS], speed, fs, params[M.P_OMEGA_EARTH], trig)
    phi0 = u_in[M.U_EQUIVALENCE_RATIO]
    dct = V.engine_value(veh, ev.point, V.EN_DCT_DPHI, loads[M.L_MACH], loads[M.L_DYNAMIC_PRESSURE], phi0)
    cos_eps, sin_eps = V.elevation_trig(ev.point, u_in[M.U_THRUST_ELEVATION])
    cos_a, sin_a, _, _ = V.alpha_beta_trig(ev.point, loads[M.L_ALPHA], loads[M.L_BETA])
    robust = gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST
    q = loads[M.L_DYNAMIC_PRESSURE]
    # dG_V/dC_T of eq 6.20a without the engine's slope: q/m (cos eps cos alpha - sin eps sin alpha)
    g_ct = q / x[M.X_MASS] * (cos_eps * cos_a - sin_eps * sin_a)
    if robust and abs(g_ct) > 1e-12:
        # robust law 15: the increment of C_T that eq 6.19a asks for, inverted along the engine table
        phi = V.engine_phi_for_ct(veh, ev.point, loads[M.L_MACH], q, phi0, (nu_v - vdot0) / g_ct, gnc[C.G_PHI_MAX])
    else:
        phi = throttle_indi_trig(phi0, nu_v, vdot0, dct, q, x[M.X_MASS], cos_eps, sin_eps, cos_a, sin_a,
                                 gnc[C.G_PHI_MAX])
    # the axial load itself (body x, thrust along the vectored line): at a high angle of attack much
    # of the thrust goes into lift, so the speed cap alone lets the axial load exceed its limit
    # (thesis Table 8.6: 1 g0). The incremental engine model bounds the equivalence ratio.
    gain_x = q * dct * cos_eps
    axial_room = gnc[C.G_NU_V_CAP] * x[M.X_MASS] - loads[M.L_F_AERO] - loads[M.L_F_THRUST]
    if robust:
        gain_ct = q * cos_eps  # the same bound, inverted along the table (law 15)
        if gain_ct > 1e-9 and dct > 0.0:
            phi = min(phi, V.engine_phi_for_ct(veh, ev.point, loads[M.L_MACH], q, phi0, axial_room / gain_ct,
                                               gnc[C.G_PHI_MAX]))
    elif gain_x > 1e-9:
        phi = min(phi, max(phi0 + axial_room / gain_x, 0.0))
    if robust:  # robust law 13: the cut-off located inside the coming step
        phi *= RB.cutoff_fraction(fs[FS_ALTITUDE], speed * cos_sin(trig, T_GAMMA, fs[FS_FLIGHT_PATH_ANGLE])[1],
                                  gnc[C.G_H_CUTOFF],
                                  gnc[C.G_UPDATE_PERIOD])
    u_out[M.U_EQUIVALENCE_RATIO] = phi
    cmd_out[C.C_SPEED_MAX] = v_max
    cmd_out[C.C_NU_V] = nu_v


@kernel
def stage_throttle(t, x, u_in, cmd_in, phase, params, gnc, veh, ev, u_out, cmd_out):
    """Equivalence ratio (eqs 6.9-6.10/6.11, 6.19a-6.22a); engine off in the coast."""
    evaluate_model(t, x, u_in, params, veh, ev)
    stage_throttle_core(t, x, u_in, cmd_in, phase, ev, params, gnc, veh, u_out, cmd_out)


@flat_kernel
def stage_trim_core(t, x, u_in, cmd_in, phase, ev, params, gnc, veh, u_out, cmd_out):
    """The law of :func:`stage_trim` on an evaluation (env, loads, fs) of the model at (x, u_in)."""
    loads = ev.loads
    copy_into(u_out, u_in)
    copy_into(cmd_out, cmd_in)
    cmd_out[C.C_ELEVON_TRIM] = 0.0
    if phase == C.PHASE_COAST:
        return
    mach, qdyn, alpha = loads[M.L_MACH], loads[M.L_DYNAMIC_PRESSURE], loads[M.L_ALPHA]
    s_ref, b_ref, c_ref = params[M.P_S_REF], params[M.P_B_REF], params[M.P_C_REF]
    x_cg, iyy = loads[M.L_X_CG], loads[M.L_IYY]
    canard = u_in[M.U_CANARD]
    # natural (body) pitching moment about the c.g., lift transfer included
    point = ev.point
    cd = V.basic_value(veh, point, V.BASIC_CD)
    cl = V.basic_value(veh, point, V.BASIC_CL)
    cm = V.basic_value(veh, point, V.BASIC_CM)
    use_canard = mach <= gnc[C.G_CANARD_MACH]
    if use_canard:
        V.point_locate_canard(veh, point, mach, canard, alpha)
        cd += V.canard_value(veh, point, V.CA_CD)
        cl += V.canard_value(veh, point, V.CA_CL)
        cm += V.canard_value(veh, point, V.CA_CM)
    cos_a, sin_a, cos_b, sin_b = V.alpha_beta_trig(point, alpha, loads[M.L_BETA])  # the loads' evaluation's
    _, _, _, _, m_pitch, _ = A.aero_forces_moments_trig(cd, 0.0, cl, 0.0, cm, 0.0, qdyn, cos_a, sin_a, cos_b, sin_b,
                                                        s_ref, b_ref, c_ref, x_cg)
    p, r = x[M.X_RATE], x[M.X_RATE + 2]
    gyro = (loads[M.L_IZZ] - loads[M.L_IXX]) * p * r
    if use_canard:
        qdot0 = (m_pitch + gyro) / iyy
        sa, ca = math.sin(alpha), math.cos(alpha)
        dcz = (-V.canard_value(veh, point, V.CA_DCD_DDELTA) * sa
               - V.canard_value(veh, point, V.CA_DCL_DDELTA) * ca)
        dm = qdyn * s_ref * (c_ref * V.canard_value(veh, point, V.CA_DCM_DDELTA) - dcz * x_cg)
        target = canard + trim_increment(qdot0, iyy, dm)
        u_out[M.U_CANARD] = limit_command(canard, target, gnc[C.G_MAX_STEP], -gnc[C.G_CANARD_LIMIT],
                                          gnc[C.G_CANARD_LIMIT])
    else:
        u_out[M.U_CANARD] = 0.0  # retracted above Mach 0.9
        eps = u_in[M.U_THRUST_ELEVATION]
        qdot0 = (m_pitch + loads[M.L_M_THRUST + 1] + gyro) / iyy
        if gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST and gnc[C.G_ELEVON_TRIM_MAX] > 0.0:  # issue 12, robust law 6
            m_elevon, elevon_trim = robust_elevon_trim(-(m_pitch + gyro), loads, u_in, params, gnc, veh, point)
            cmd_out[C.C_ELEVON_TRIM] = elevon_trim
            qdot0 += m_elevon / iyy  # the thrust vector trims the rest; the rate INDI puts the elevons there
        dm = tvc_pitch_effectiveness_cos(loads[M.L_THRUST], V.elevation_trig(point, eps)[0], x_cg,
                                         params[M.P_COT_AFT_OF_MRC])
        target = eps + trim_increment(qdot0, iyy, dm)
        u_out[M.U_THRUST_ELEVATION] = limit_command(eps, target, gnc[C.G_MAX_STEP], -gnc[C.G_TVC_LIMIT],
                                                    gnc[C.G_TVC_LIMIT])


@flat_kernel
def robust_elevon_trim(moment, loads, u_in, params, gnc, veh, point):
    """(elevon share of the trim moment [N m], its elevon deflection [rad]) of robust law 6 (trim.allocated_...).

    Cm_delta of both elevons with the lift transfer (eq 6.31-6.32) at their current deflections; the
    trim-drag curvature k from the secant of the tabulated elevon CD over 5 deg towards the trim side.
    ``point`` is located at the instant's (Mach, alpha).
    """
    alpha, qdyn, x_cg = loads[M.L_ALPHA], loads[M.L_DYNAMIC_PRESSURE], loads[M.L_X_CG]
    s_ref, c_ref = params[M.P_S_REF], params[M.P_C_REF]
    sa, ca = math.sin(alpha), math.cos(alpha)
    cm_delta = 0.0
    for s, d in ((V.S_ELEVON_LEFT, u_in[M.U_ELEVON_LEFT]), (V.S_ELEVON_RIGHT, u_in[M.U_ELEVON_RIGHT])):
        cz = (-V.surface_value_at(veh, point, s, V.SC_DCD_DDELTA, d) * sa
              - V.surface_value_at(veh, point, s, V.SC_DCL_DDELTA, d) * ca)
        cm_delta += V.surface_value_at(veh, point, s, V.SC_DCM_DDELTA, d) - cz * x_cg / c_ref
    if abs(cm_delta) < 1e-9 or qdyn <= 0.0:
        return 0.0, 0.0
    d0 = 5.0 * C.DEG * (1.0 if moment * cm_delta >= 0.0 else -1.0)
    k = (V.surface_value_at(veh, point, V.S_ELEVON_LEFT, V.SC_CD, d0)
         - V.surface_value_at(veh, point, V.S_ELEVON_LEFT, V.SC_CD, 0.0)
         + V.surface_value_at(veh, point, V.S_ELEVON_RIGHT, V.SC_CD, d0)
         - V.surface_value_at(veh, point, V.S_ELEVON_RIGHT, V.SC_CD, 0.0)) / (d0 * d0)
    m_elevon = allocated_elevon_trim_moment(moment, loads[M.L_THRUST], loads[M.L_X_CG] - params[M.P_COT_AFT_OF_MRC],
                                            qdyn, s_ref, c_ref, cm_delta, max(k, 0.0), gnc[C.G_ELEVON_TRIM_MAX])
    return m_elevon, m_elevon / (qdyn * s_ref * c_ref * cm_delta)


@kernel
def stage_trim(t, x, u_in, cmd_in, phase, params, gnc, veh, ev, u_out, cmd_out):
    """Canard (M <= 0.9, eqs 6.35-6.38) or thrust-vector (eqs 6.39-6.42) trim of the natural pitch moment."""
    evaluate_model(t, x, u_in, params, veh, ev)
    stage_trim_core(t, x, u_in, cmd_in, phase, ev, params, gnc, veh, u_out, cmd_out)


@flat_kernel
def stage_attitude_guidance_core(t, x, u_in, cmd_in, phase, ev, params, gnc, veh, u_out, cmd_out):
    """The law of :func:`stage_attitude_guidance` on an evaluation (env, loads, fs) of the model at (x, u_in)."""
    env, loads, fs = ev.env, ev.loads, ev.fs
    copy_into(u_out, u_in)
    copy_into(cmd_out, cmd_in)
    altitude, speed = fs[FS_ALTITUDE], fs[FS_GROUND_SPEED]
    gamma, chi, lat = fs[FS_FLIGHT_PATH_ANGLE], fs[FS_HEADING], fs[FS_LATITUDE]
    mass = x[M.X_MASS]
    trig = ev.trig
    f_v, f_gamma, f_chi, lift, side, gravity = trajectory_forces(x, env, loads, fs, trig)
    _, gdot0, cdot0 = _trajectory_rates(f_v, f_gamma, f_chi, mass, speed, fs, params[M.P_OMEGA_EARTH], trig)
    cmd_out[C.C_GAMMADOT0] = gdot0
    cmd_out[C.C_CHIDOT0] = cdot0
    cmd_out[C.C_BETA_CMD] = 0.0
    if phase == C.PHASE_ASCENT:
        gamma_ref = gamma_reference(altitude, gnc)
        nu_gamma = gnc[C.G_K_GAMMA] * (gamma_ref - gamma)
        mach, qdyn, alpha = loads[M.L_MACH], loads[M.L_DYNAMIC_PRESSURE], loads[M.L_ALPHA]
        point = ev.point
        cl_alpha = (V.basic_value(veh, point, V.BASIC_DCL_DALPHA)
                    + V.surface_value_at(veh, point, V.S_ELEVON_LEFT, V.SC_DCL_DALPHA, u_in[M.U_ELEVON_LEFT])
                    + V.surface_value_at(veh, point, V.S_ELEVON_RIGHT, V.SC_DCL_DALPHA, u_in[M.U_ELEVON_RIGHT]))
        if mach <= gnc[C.G_CANARD_MACH]:
            V.point_locate_canard(veh, point, mach, u_in[M.U_CANARD], alpha)
            cl_alpha += V.canard_value(veh, point, V.CA_DCL_DALPHA)
        cmd_out[C.C_GAMMA_REF] = gamma_ref
        gdot_inverted = gdot0
        if gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST:  # issue 12, robust law 1: hedge the elevon lift out
            trim = cmd_in[C.C_ELEVON_TRIM]  # the lift of the allocated elevon trim (law 6) stays in
            gdot_inverted = RB.hedged_flight_path_rate(gdot0, qdyn * params[M.P_S_REF] * (
                V.surface_value_at(veh, point, V.S_ELEVON_LEFT, V.SC_CL, u_in[M.U_ELEVON_LEFT])
                + V.surface_value_at(veh, point, V.S_ELEVON_RIGHT, V.SC_CL, u_in[M.U_ELEVON_RIGHT])
                - V.surface_value_at(veh, point, V.S_ELEVON_LEFT, V.SC_CL, trim)
                - V.surface_value_at(veh, point, V.S_ELEVON_RIGHT, V.SC_CL, trim)),
                mass, speed, fs[FS_BANK])
        cmd_out[C.C_ALPHA_CMD] = alpha_indi_trig(alpha, nu_gamma, gdot_inverted, cl_alpha, qdyn, params[M.P_S_REF],
                                                 mass, speed, cos_sin(trig, T_BANK, fs[FS_BANK])[0],
                                                 gnc[C.G_ALPHA_MIN], gnc[C.G_ALPHA_MAX])
        inclination_cmd = R.commanded_inclination(altitude, gnc[C.G_TARGET_INCLINATION], gnc[C.G_H_PULL_UP],
                                                  gnc[C.G_DELTA_I0], gnc[C.G_STEEPNESS], gnc[C.G_X_HALF])
        robust = gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST
        if robust:  # issue 12, robust law 10: hand over only where the heading law is ill-conditioned in latitude
            near_vertex = RB.near_latitude_vertex(inclination_cmd, lat, gnc[C.G_VERTEX_GUARD])
        else:
            near_vertex = abs(math.cos(inclination_cmd) / math.cos(lat)) > NEAR_VERTEX_SIN_HEADING
        if gnc[C.G_HEADING_GUIDANCE] > 0.5 and not near_vertex:
            if robust:  # issue 12, robust law 11: the reference on the branch (north/southbound) being flown
                heading_ref = RB.ground_heading_on_branch(inclination_cmd, lat, math.cos(chi) < 0.0,
                                                          gnc[C.G_TARGET_SPEED],
                                                          params[M.P_OMEGA_EARTH] * params[M.P_R_EARTH])
            else:
                heading_ref = heading_reference(altitude, lat, gnc, params[M.P_OMEGA_EARTH] * params[M.P_R_EARTH])
            nu_chi = gnc[C.G_K_CHI] * wrap_angle(heading_ref - chi)
            cmd_out[C.C_HEADING_REF] = heading_ref
            side_bank = side
            if robust:  # issue 12, robust law 8: the surfaces' side force stays out of the bank NDI
                side_bank = RB.hedged_side_force(side, qdyn * params[M.P_S_REF] * (
                    V.surface_value_at(veh, point, V.S_ELEVON_LEFT, V.SC_CY, u_in[M.U_ELEVON_LEFT])
                    + V.surface_value_at(veh, point, V.S_ELEVON_RIGHT, V.SC_CY, u_in[M.U_ELEVON_RIGHT])
                    + V.surface_value_at(veh, point, V.S_RUDDER, V.SC_CY, u_in[M.U_RUDDER])))
            cos_bank, sin_bank = cos_sin(trig, T_BANK, fs[FS_BANK])
            bank_cmd = bank_ndi_trig(lift, side_bank, cos_bank, sin_bank, mass, speed, cos_sin(trig, T_GAMMA, gamma)[0],
                                     cos_sin(trig, T_CHI, chi)[1], fs[FS_RADIUS], tan_of(trig, T_TAN_LATITUDE, lat),
                                     gravity, nu_gamma, nu_chi, gnc[C.G_NU_GAMMA_WEIGHT])
            if robust:  # issue 12, robust law 12: bank no further than the lift (alpha and trim) can carry
                alpha_allowed = gnc[C.G_ALPHA_MAX] - gnc[C.G_ALPHA_ERROR_ASCENT]
                if alpha_change_blocked(1.0, loads, u_in, params, gnc, veh, point):
                    alpha_allowed = alpha
                bank_max = RB.lift_bank_limit(fs[FS_BANK], lift, qdyn * params[M.P_S_REF] * cl_alpha, alpha,
                                              alpha_allowed, gnc[C.G_BANK_LIMIT])
                bank_cmd = RB.limited_bank_command(fs[FS_BANK], bank_cmd, bank_max, gnc[C.G_BANK_ERROR_MAX])
            cmd_out[C.C_BANK_CMD] = bank_cmd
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
    if gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST and phase != C.PHASE_COAST:  # issue 12, robust laws 3, 4 and 9
        cmd_out[C.C_ALPHA_CMD] = robust_alpha_command(phase, cmd_out[C.C_ALPHA_CMD], loads, u_in, params, gnc, veh,
                                                      ev.point)
        cmd_out[C.C_BANK_CMD] = RB.limited_bank_command(fs[FS_BANK], cmd_out[C.C_BANK_CMD], gnc[C.G_BANK_LIMIT],
                                                        gnc[C.G_BANK_ERROR_MAX])


@kernel
def robust_alpha_command(phase, alpha_cmd, loads, u_in, params, gnc, veh, point):
    """Robust laws 3 (alpha reference limiter) and 4 (thrust-vector saturation hedge) of gnc.robust.

    ``point`` is located at the instant's (Mach, alpha)."""
    alpha = loads[M.L_ALPHA]
    max_error = gnc[C.G_ALPHA_ERROR_ASCENT] if phase == C.PHASE_ASCENT else gnc[C.G_ALPHA_ERROR_PULL_UP]
    cmd = RB.limited_alpha_command(alpha, alpha_cmd, max_error)
    return _saturation_hedge(alpha, cmd, loads, u_in, params, gnc, veh, point)


@kernel
def _saturation_hedge(alpha, cmd, loads, u_in, params, gnc, veh, point):
    """Robust law 4 (robust.saturation_hedged_alpha) on the instant's loads; ``point`` at (Mach, alpha)."""
    eps = u_in[M.U_THRUST_ELEVATION]
    if loads[M.L_MACH] > gnc[C.G_CANARD_MACH] and abs(eps) >= gnc[C.G_TVC_LIMIT] - gnc[C.G_TVC_MARGIN]:
        da = 0.25 * C.DEG
        slope = RB.natural_pitch_moment_slope(
            V.basic_value_at_alpha(veh, point, V.BASIC_CM, alpha + da),
            V.basic_value_at_alpha(veh, point, V.BASIC_CM, alpha - da), da,
            V.basic_value(veh, point, V.BASIC_DCL_DALPHA), alpha, loads[M.L_X_CG], params[M.P_C_REF])
        elevon = 0.5 * (u_in[M.U_ELEVON_LEFT] + u_in[M.U_ELEVON_RIGHT])
        cmd = RB.saturation_hedged_alpha(alpha, cmd, eps, gnc[C.G_TVC_LIMIT], gnc[C.G_TVC_MARGIN],
                                         1.0 if slope >= 0.0 else -1.0, elevon,
                                         gnc[C.G_ELEVON_TRIM_SHARE] * gnc[C.G_ELEVON_LIMIT])
    return cmd


@kernel
def alpha_change_blocked(direction, loads, u_in, params, gnc, veh, point):
    """True when robust law 4 holds an alpha change of sign ``direction`` (pitch trim authority spent)."""
    alpha = loads[M.L_ALPHA]
    return _saturation_hedge(alpha, alpha + direction * C.DEG, loads, u_in, params, gnc, veh, point) == alpha


@kernel
def stage_attitude_guidance(t, x, u_in, cmd_in, phase, params, gnc, veh, ev, u_out, cmd_out):
    """Commanded alpha (INDI, eq 6.21b; or the pull-up reference), bank (NDI, eq 6.48) and sideslip (0)."""
    evaluate_model(t, x, u_in, params, veh, ev)
    stage_attitude_guidance_core(t, x, u_in, cmd_in, phase, ev, params, gnc, veh, u_out, cmd_out)


@kernel
def vertical_frame_rate_in_body(x, fs, params, trig, out):
    """Rotation rate of the local vertical frame w.r.t. inertial space, in body axes (Earth rate + transport rate)."""
    lat = fs[FS_LATITUDE]
    r = fs[FS_RADIUS]
    omega = params[M.P_OMEGA_EARTH]
    vn, ve = fs[FS_VELOCITY_NORTH], fs[FS_VELOCITY_EAST]
    # in NED axes: Earth rotation [w cos(lat), 0, -w sin(lat)] plus transport [ve/r, -vn/r, -ve tan(lat)/r]
    cos_lat, sin_lat = cos_sin(trig, T_LATITUDE, lat)
    w0 = omega * cos_lat + ve / r
    w1 = -vn / r
    w2 = -omega * sin_lat - ve * tan_of(trig, T_TAN_LATITUDE, lat) / r
    rn0, rn1, rn2, e0, e1, e2, n0, n1, n2 = _local_axes(x)
    wi0 = w0 * n0 + w1 * e0 - w2 * rn0
    wi1 = w0 * n1 + w1 * e1 - w2 * rn1
    wi2 = w0 * n2 + w1 * e2 - w2 * rn2
    c00, c01, c02, c10, c11, c12, c20, c21, c22 = M.quaternion_matrix(
        x[M.X_QUAT], x[M.X_QUAT + 1], x[M.X_QUAT + 2], x[M.X_QUAT + 3])
    out[0] = c00 * wi0 + c10 * wi1 + c20 * wi2
    out[1] = c01 * wi0 + c11 * wi1 + c21 * wi2
    out[2] = c02 * wi0 + c12 * wi1 + c22 * wi2


@flat_kernel
def stage_rates_core(t, x, u_in, cmd_in, phase, ev, params, gnc, veh, u_out, cmd_out):
    """Commanded body rates by NDI (eqs 6.23-6.27), gains of eq 6.50a in the ascent, 6.50b after, on an evaluation
    (env, loads, fs) of the model at (x, u_in) (the first law of :func:`stage_attitude_control`)."""
    loads, fs = ev.loads, ev.fs
    copy_into(u_out, u_in)
    copy_into(cmd_out, cmd_in)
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
    frame_rate = ev.vectors[W_FRAME_RATE]
    trig = ev.trig
    vertical_frame_rate_in_body(x, fs, params, trig, frame_rate)
    ca, sa, cb, sb = V.alpha_beta_trig(ev.point, alpha, beta)
    cs, ss = cos_sin(trig, T_BANK, bank)
    cg, sg = cos_sin(trig, T_GAMMA, fs[FS_FLIGHT_PATH_ANGLE])
    p_cmd, q_cmd, r_cmd = body_rate_command_trig(nu_bank, nu_alpha, nu_beta, ca, sa, cb, sb, cs, ss, cg, sg,
                                                 cmd_in[C.C_GAMMADOT0], cmd_in[C.C_CHIDOT0], frame_rate)
    cmd_out[C.C_P_CMD] = p_cmd
    cmd_out[C.C_Q_CMD] = q_cmd
    cmd_out[C.C_R_CMD] = r_cmd


@flat_kernel
def stage_deflections_core(t, x, u_in, cmd_in, phase, ev, params, gnc, veh, u_out, cmd_out):
    """Elevon and rudder commands by INDI (eqs 6.28-6.34, limits 6.43), RCS coefficients in the coast (6.44-6.46), on
    an evaluation (env, loads, fs) of the model at (x, u_in) (the second law of :func:`stage_attitude_control`)."""
    loads = ev.loads
    copy_into(u_out, u_in)
    copy_into(cmd_out, cmd_in)
    omega = x[M.X_RATE:M.X_RATE + 3]
    inertia, omegadot0, nu = ev.vectors[W_INERTIA], ev.vectors[W_OMEGADOT0], ev.vectors[W_NU]
    inertia[0], inertia[1], inertia[2] = loads[M.L_IXX], loads[M.L_IYY], loads[M.L_IZZ]
    h0, h1, h2 = inertia[0] * omega[0], inertia[1] * omega[1], inertia[2] * omega[2]
    gyro0, gyro1, gyro2 = omega[1] * h2 - omega[2] * h1, omega[2] * h0 - omega[0] * h2, omega[0] * h1 - omega[1] * h0
    omegadot0[0] = (loads[M.L_M_AERO] + loads[M.L_M_THRUST] + loads[M.L_M_RCS] - gyro0) / inertia[0]
    omegadot0[1] = (loads[M.L_M_AERO + 1] + loads[M.L_M_THRUST + 1] + loads[M.L_M_RCS + 1] - gyro1) / inertia[1]
    omegadot0[2] = (loads[M.L_M_AERO + 2] + loads[M.L_M_THRUST + 2] + loads[M.L_M_RCS + 2] - gyro2) / inertia[2]
    nu[0] = gnc[C.G_K_P] * (cmd_in[C.C_P_CMD] - omega[0])
    nu[1] = gnc[C.G_K_Q] * (cmd_in[C.C_Q_CMD] - omega[1])
    nu[2] = gnc[C.G_K_R] * (cmd_in[C.C_R_CMD] - omega[2])
    qdyn = loads[M.L_DYNAMIC_PRESSURE]
    s_ref, b_ref, c_ref = params[M.P_S_REF], params[M.P_B_REF], params[M.P_C_REF]
    if phase == C.PHASE_COAST:
        du = ev.vectors[W_INCREMENT]
        rcs_effectiveness(qdyn, s_ref, b_ref, c_ref, ev.solve.effectiveness)
        indi_increment_into(inertia, nu, omegadot0, ev.solve, du)
        for k in range(3):
            u_out[M.U_RCS_X + k] = u_in[M.U_RCS_X + k] + du[k]
        if gnc[C.G_CONTROL_LAW] == C.LAW_ROBUST:  # issue 12, robust law 5: surfaces back to neutral
            for k in (M.U_ELEVON_LEFT, M.U_ELEVON_RIGHT, M.U_RUDDER):
                u_out[k] = RB.neutral_surface(u_in[k], gnc[C.G_MAX_STEP])
        return
    alpha = loads[M.L_ALPHA]
    d_el, d_er, d_r = u_in[M.U_ELEVON_LEFT], u_in[M.U_ELEVON_RIGHT], u_in[M.U_RUDDER]
    cos_a, sin_a, _, _ = V.alpha_beta_trig(ev.point, alpha, loads[M.L_BETA])
    surface_effectiveness_trig(
        qdyn, s_ref, b_ref, c_ref, loads[M.L_X_CG], sin_a, cos_a,
        V.surface_value_at(veh, ev.point, V.S_ELEVON_LEFT, V.SC_DCROLL_DDELTA, d_el),
        V.surface_value_at(veh, ev.point, V.S_ELEVON_RIGHT, V.SC_DCROLL_DDELTA, d_er),
        V.surface_value_at(veh, ev.point, V.S_RUDDER, V.SC_DCROLL_DDELTA, d_r),
        V.surface_value_at(veh, ev.point, V.S_ELEVON_LEFT, V.SC_DCM_DDELTA, d_el),
        V.surface_value_at(veh, ev.point, V.S_ELEVON_RIGHT, V.SC_DCM_DDELTA, d_er),
        V.surface_value_at(veh, ev.point, V.S_RUDDER, V.SC_DCN_DDELTA, d_r),
        V.surface_value_at(veh, ev.point, V.S_RUDDER, V.SC_DCY_DDELTA, d_r),
        V.surface_value_at(veh, ev.point, V.S_ELEVON_LEFT, V.SC_DCD_DDELTA, d_el),
        V.surface_value_at(veh, ev.point, V.S_ELEVON_RIGHT, V.SC_DCD_DDELTA, d_er),
        V.surface_value_at(veh, ev.point, V.S_ELEVON_LEFT, V.SC_DCL_DDELTA, d_el),
        V.surface_value_at(veh, ev.point, V.S_ELEVON_RIGHT, V.SC_DCL_DDELTA, d_er), ev.solve.effectiveness)
    du = ev.vectors[W_INCREMENT]
    indi_increment_into(inertia, nu, omegadot0, ev.solve, du)
    step = gnc[C.G_MAX_STEP]
    if phase == C.PHASE_PULL_UP:
        step = min(step, pull_up_max_step(step, qdyn, gnc[C.G_Q_LIMIT]))
    u_out[M.U_ELEVON_LEFT] = limit_command(d_el, d_el + du[0], step, -gnc[C.G_ELEVON_LIMIT], gnc[C.G_ELEVON_LIMIT])
    u_out[M.U_ELEVON_RIGHT] = limit_command(d_er, d_er + du[1], step, -gnc[C.G_ELEVON_LIMIT], gnc[C.G_ELEVON_LIMIT])
    u_out[M.U_RUDDER] = limit_command(d_r, d_r + du[2], step, -gnc[C.G_RUDDER_LIMIT], gnc[C.G_RUDDER_LIMIT])
    for k in range(3):
        u_out[M.U_RCS_X + k] = 0.0


@kernel
def stage_attitude_control(t, x, u_in, cmd_in, phase, params, gnc, veh, ev, u_out, cmd_out):
    """Attitude control (the design card's box): body-rate commands by NDI (eqs 6.23-6.27, gains 6.50a/b), then
    elevon and rudder commands by INDI (eqs 6.28-6.34, limits 6.43) or RCS coefficients in the coast (6.44-6.46).

    One evaluation of the model serves both laws: the rate law leaves the actuators as they are, so the
    surface law would evaluate the model at the same (t, x, u) (the fast path's gnc_update does the same).
    """
    evaluate_model(t, x, u_in, params, veh, ev)
    stage_rates_core(t, x, u_in, cmd_in, phase, ev, params, gnc, veh, ev.u_a, ev.c_a)
    stage_deflections_core(t, x, ev.u_a, ev.c_a, phase, ev, params, gnc, veh, u_out, cmd_out)


@entry_kernel
def gnc_update(t, x, u_held, phase, params, gnc, veh, ev, evaluated, u_new, cmd):
    """The whole chain of one update instant (the fast path's call).

    The same stage laws in the same order as the Diagram's G&C systems. The vehicle model is
    evaluated once per distinct actuator vector, and incrementally: the throttle and the trim
    change only the equivalence ratio, the thrust elevation and the canard, so after them only
    those terms are recomputed (:func:`reevaluate_model`); the alpha/bank, rate and surface
    stages do not change the actuators before the last of them. ``evaluated``: ev.env, ev.loads
    and ev.point already hold the model at (x, u_held) (the simulator's post-step evaluation with
    no actuator bias), so only the flight state is computed. The numbers are those of the separate
    evaluations of the Diagram's systems.
    """
    u_a, u_b, c_a, c_b = ev.u_a, ev.u_b, ev.c_a, ev.c_b
    c_a[:] = 0.0
    if evaluated:
        evaluate_flight_state(t, x, params, ev)
    else:
        evaluate_model(t, x, u_held, params, veh, ev)
    stage_throttle_core(t, x, u_held, c_a, phase, ev, params, gnc, veh, u_a, c_b)
    reevaluate_model(t, x, u_held, u_a, params, veh, ev)
    stage_trim_core(t, x, u_a, c_b, phase, ev, params, gnc, veh, u_b, c_a)
    reevaluate_model(t, x, u_a, u_b, params, veh, ev)
    stage_attitude_guidance_core(t, x, u_b, c_a, phase, ev, params, gnc, veh, u_a, c_b)
    stage_rates_core(t, x, u_a, c_b, phase, ev, params, gnc, veh, u_b, c_a)
    stage_deflections_core(t, x, u_b, c_a, phase, ev, params, gnc, veh, u_new, cmd)


@kernel
def blend_commands(share, following, u_next, u_new):
    """``u_new`` moved by ``share`` toward ``u_next`` (the next phase's chain, robust law 16); before the coast
    the equivalence ratio stays this phase's, which law 13 has already cut by the share of the period flown
    above the cut-off altitude."""
    for k in range(u_new.shape[0]):
        if following == C.PHASE_COAST and k == M.U_EQUIVALENCE_RATIO:
            continue
        u_new[k] = u_new[k] + share * (u_next[k] - u_new[k])


@entry_kernel
def blend_next_phase(t, x, u_held, share, phase, params, gnc, veh, ev, u_new):
    """Robust law 16 (:func:`phase_switch_share`): ``u_new``, this phase's commands of the update, moved by
    ``share`` toward those the next phase's chain gives from the same held commands (the whole chain of
    :func:`gnc_update`, into ev.u_c; :func:`blend_commands`). The commands vector stays this phase's. The Drake
    Diagram's call; the fast path's loop makes the same two calls itself, so that it links one gnc_update."""
    following = phase + 1
    # np.bool_(False), typed bool: the constant False would compile a gnc_update of its own (Literal[bool])
    gnc_update(t, x, u_held, following, params, gnc, veh, ev, np.bool_(False), ev.u_c, ev.c_c)
    blend_commands(share, following, ev.u_c, u_new)
